"""The report's sections, one module each; :mod:`rrtqx_verify.report.registry` lists them in order.

Every module has ``run(rep, ctx)`` (``run(rep, ctx, scenario)`` for the per-scenario sections),
which appends its claims and checks to the :class:`~rrtqx_verify.report.model.Report` and records
its numbers under ``rep.sections[name]``, and, where the section has a part of ``report.md`` of its
own, ``markdown(data) -> list of lines``.
"""
