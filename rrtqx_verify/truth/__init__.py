"""The model-based ground truth: what the learner and the navigation are measured against.

=====================================  ==========================================================
module                                 holds
=====================================  ==========================================================
:mod:`~rrtqx_verify.truth.riccati`     the game Riccati ODE (11): CasADi (cvodes) and scipy
:mod:`~rrtqx_verify.truth.gamma`       gamma* (SDP and Hamiltonian bisection, certified), gamma_T
:mod:`~rrtqx_verify.truth.conditions`  (41)-(43), Fact 1 and the gamma bounds; suggested constants
:mod:`~rrtqx_verify.truth.summary`     the records the ``riccati`` and ``gamma`` commands print
:mod:`~rrtqx_verify.truth.oracle`      the saddle-point policy as a navigation controller
:mod:`~rrtqx_verify.truth.baselines`   zero control and the saddle-point policy on one game
=====================================  ==========================================================
"""
