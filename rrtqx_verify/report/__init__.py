"""The verification report: ``report.md`` for a person, ``report.json`` for scripts, JUnit XML for CI.

==========================================  =====================================================
module                                      holds
==========================================  =====================================================
:mod:`~rrtqx_verify.report.model`           claims, checks, the report, the context of a run
:mod:`~rrtqx_verify.report.registry`        the table of sections: names, order, pages, limits
:mod:`~rrtqx_verify.report.sections`        one module per section
:mod:`~rrtqx_verify.report.build`           the sections run, each isolated from the others
:mod:`~rrtqx_verify.report.markdown`        ``report.md``
:mod:`~rrtqx_verify.report.writers`         ``report.json`` and JUnit XML
:mod:`~rrtqx_verify.report.run`             the command: every file written atomically
==========================================  =====================================================
"""
