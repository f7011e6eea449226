"""Named mutants of the consistent learner: each breaks one law, and the convergence check must catch it.

Every mutant patches the learner's real code path (not a copy of its formula); the check is the
one ``rrtqx-verify learn`` uses (``verdict.converged``). A mutant that survived would be a missing
test or an equivalent change.
"""

from __future__ import annotations

import numpy as np
import pytest

import rrtqx.learning.hamiltonian as ham
from rrtqx.learning.consistent import ConsistentLearner
from rrtqx.scenario import load_scenario
from rrtqx_verify.checks.learn import learn_summary
from rrtqx_verify.truth.riccati import solve_riccati

ORIG_INTEGRATE = ham._integrate
ORIG_SOLVE = ConsistentLearner.solve
ORIG_FIT = ham._fit


def _flip_disturbance_term(Lmap, layout, feat, M, R, gamma2, P_T, T, nodes):
    return ORIG_INTEGRATE(Lmap, layout, feat, M, R, -gamma2, P_T, T, nodes)


def _drop_terminal_cost(Lmap, layout, feat, M, R, gamma2, P_T, T, nodes):
    return ORIG_INTEGRATE(Lmap, layout, feat, M, R, gamma2, 0.0 * P_T, T, nodes)


def _actors_never_follow(self):
    ORIG_SOLVE(self)
    self.WaT[:] = self.Wa0  # the target is the actor itself: the jump law moves nothing


def _input_block_sign(G, Hs, Y, cols):
    L, rel = ORIG_FIT(G, Hs, Y, cols)
    L = L.copy()
    L[10:18] *= -1.0  # the x (x) u block of rover-di-game (n = 4: 10 rows of x (x) x, then n m = 8)
    return L, rel


def converged(run_out) -> bool:
    """The check of ``rrtqx-verify learn``."""
    return run_out["verdict"]["converged"]


def terminal_gain_ok(run_out) -> bool:
    """The critic's gain over the last tenth of the horizon matches the truth (P(T) = P_T enters there)."""
    sc = load_scenario("rover-di-game")
    sol = solve_riccati(sc.problem, np.linspace(0.0, 10.0, 2001))
    lrn = run_out["_learner"]
    t = np.linspace(9.0, 10.0, 51)
    Kc = np.stack([lrn.critic_gains(tk)[0][0] for tk in t])
    err = np.linalg.norm(Kc - sol.K_at(t), axis=(1, 2)) / np.linalg.norm(sol.K_at(t), axis=(1, 2))
    return bool(err.max() <= 1e-3)


#: name -> (what is patched, the mutant, the check that must catch it)
MUTANTS = {
    "riccati.disturbance_term_sign": ("_integrate", _flip_disturbance_term, converged),
    "riccati.terminal_cost_dropped": ("_integrate", _drop_terminal_cost, terminal_gain_ok),
    "actor.never_follows_the_critic": ("solve", _actors_never_follow, converged),
    "regression.input_block_sign": ("_fit", _input_block_sign, converged),
}


def _learn():
    from rrtqx.sim.game import run_game

    out = learn_summary(load_scenario("rover-di-game"), "consistent", 2, seed=0)
    out["_learner"] = run_game(load_scenario("rover-di-game"), "consistent", 2, seed=0).learner_obj
    return out


def test_the_unmutated_learner_passes_every_check():
    out = _learn()
    assert all(check(out) for _, _, check in MUTANTS.values())


@pytest.mark.parametrize("name", sorted(MUTANTS))
def test_mutant_is_caught(name, monkeypatch):
    where, fn, check = MUTANTS[name]
    if where == "solve":
        monkeypatch.setattr(ConsistentLearner, "solve", fn)
    else:
        monkeypatch.setattr(ham, where, fn)
    out = _learn()
    assert not check(out), (name, out["gain_error"], out["verdict"])
