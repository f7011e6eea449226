"""``rrtqx-verify tune``: the learner's constants chosen by simulation, inside the conditions.

==================================  ===========================================================
module                              holds
==================================  ===========================================================
:mod:`~rrtqx_verify.tune.space`     the constants searched, drawn inside the bounds of ``gains``
:mod:`~rrtqx_verify.tune.search`    the seeded search, the Pareto front, held-out re-measurement
:mod:`~rrtqx_verify.tune.output`    the TOML, the tuned scenario file, the table, the figure
==================================  ===========================================================
"""
