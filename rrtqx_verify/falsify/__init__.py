"""Falsification of the navigation: an optimiser searches admissible disturbances for a violation of
the specification, written in signal temporal logic and monitored by rtamt.

- :mod:`~rrtqx_verify.falsify.spec`: the specification, the signals it reads, its robustness (rtamt);
- :mod:`~rrtqx_verify.falsify.signals`: piecewise-constant admissible disturbances as a vector in ``[-1, 1]^N``;
- :mod:`~rrtqx_verify.falsify.simulate`: one candidate through the whole closed loop;
- :mod:`~rrtqx_verify.falsify.search`: CMA-ES from the box's vertices within a budget of simulations;
- :mod:`~rrtqx_verify.falsify.falsifier`: :func:`falsify_navigation`, the counterexample saved as a replay file;
- :mod:`~rrtqx_verify.falsify.output`: the verdict line, the table and the figure of ``rrtqx-verify falsify``.
"""

from rrtqx_verify.falsify.falsifier import falsify_navigation

__all__ = ["falsify_navigation"]
