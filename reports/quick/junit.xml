<?xml version="1.0" encoding="utf-8"?>
<testsuite name="rrtqx-verify" tests="33" failures="0" errors="0" skipped="0">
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
  <testcase classname="proofs" name="proofs.truth.closed_form" />
  <testcase classname="proofs" name="proofs.truth.care_limit" />
  <testcase classname="proofs" name="proofs.truth.gamma_T" />
  <testcase classname="proofs" name="proofs.theorem1" />
  <testcase classname="proofs" name="proofs.lemma1" />
  <testcase classname="proofs" name="proofs.lemma2" />
  <testcase classname="proofs" name="proofs.laws.paper" />
  <testcase classname="proofs" name="proofs.laws.consistent" />
  <testcase classname="proofs" name="proofs.fixedpoint.control_actor" />
  <testcase classname="proofs" name="proofs.fixedpoint.disturbance_actor" />
  <testcase classname="planner" name="planner.dijkstra" />
  <testcase classname="planner" name="planner.edges" />
  <testcase classname="navigation" name="navigation.clearance_geometry" />
  <testcase classname="navigation" name="navigation.rover-di" />
  <testcase classname="navigation" name="navigation.uam-city" />
  <testcase classname="navigation" name="navigation.uam-city.clearance_geometry" />
  <testcase classname="navigation" name="navigation.uam-city.fleet" />
  <testcase classname="robustness" name="robustness.certificate.worst_case" />
  <testcase classname="robustness" name="robustness.certificate.sampled" />
  <testcase classname="robustness" name="robustness.tube.soundness" />
  <testcase classname="robustness" name="robustness.falsifier.finds_collision" />
</testsuite>
