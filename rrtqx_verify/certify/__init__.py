"""What holds for every admissible disturbance: certificates checked against simulations that could
break them.

========================================  =====================================================
module                                    holds
========================================  =====================================================
:mod:`~rrtqx_verify.certify.attenuation`  the gamma a policy's gain certifies (the closed-loop
                                          game Riccati equation), its worst-case cost and
                                          disturbance
:mod:`~rrtqx_verify.certify.learned`      the certificate of a learned gain, beside the
                                          saddle-point policy and zero control, and its checks
========================================  =====================================================
"""
