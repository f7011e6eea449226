<?xml version="1.0" encoding="utf-8"?>
<testsuite name="rrtqx-verify" tests="14" failures="0" errors="0" skipped="0">
  <testcase classname="gamma_star" name="gamma_star.sdp_vs_hamiltonian.paper-vi-a" />
  <testcase classname="gamma_star" name="gamma_star.certificate.paper-vi-a" />
  <testcase classname="gamma_T" name="gamma_T.below_gamma_star.paper-vi-a" />
  <testcase classname="riccati" name="riccati.backends.paper-vi-b" />
  <testcase classname="gamma_star" name="gamma_star.sdp_vs_hamiltonian.paper-vi-b" />
  <testcase classname="gamma_star" name="gamma_star.certificate.paper-vi-b" />
  <testcase classname="gamma_T" name="gamma_T.below_gamma_star.paper-vi-b" />
  <testcase classname="learning" name="learning.paper-vi-b-game.consistent" />
  <testcase classname="learning" name="learning.rover-di-game.consistent" />
  <testcase classname="learning" name="learning.paper-vi-b-game.consistent.online" />
  <testcase classname="learning" name="learning.rover-di-game.consistent.online" />
  <testcase classname="learning" name="learning.consistent.random_games" />
  <testcase classname="proofs" name="proofs.can_fail" />
  <testcase classname="navigation" name="navigation.rover-di" />
</testsuite>
