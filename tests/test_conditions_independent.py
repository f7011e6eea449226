"""``conditions.py`` against the independent computation of (41)-(43), Fact 1 and the gamma conditions.

The agreement on presets and random constants (both sides of every bound), the constants of
``rrtqx-verify gains --suggest``, and named mutants of ``conditions.py`` (a source edit on a copy
imported under another name), each caught by the check ``conditions.independent``.

Pure formulas: gamma.py's ``gamma_horizon`` (3 s a game) is replaced by this module's gamma_T, memoised
per game, so that the tests are about every other condition; the gamma_T of the two agree because
gamma.py's own conjugate-point test (the one its bisection runs) finds a conjugate point just below ours
and none just above (the report's check compares the real ``gamma_horizon``).
"""

from __future__ import annotations

import dataclasses
import math
import importlib.util
import json
import sys
import tomllib
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from rrtqx.errors import ParameterError
from rrtqx.scenario import load_scenario
from rrtqx_verify.checks import conditions_independent as ci
from rrtqx_verify.truth import conditions as co

_GT: dict = {}
_Q: dict = {}
_TRUTH: dict = {}
_REAL_GAMMA_T = ci.gamma_T


def _pkey(p):
    """A game without its gamma (gamma_T does not depend on it)."""
    return tuple(np.asarray(a, float).tobytes() for a in (p.A, p.B, p.F, p.M, p.R, p.P_T)) + (float(p.T),)


def _key(sc):
    g = sc.game
    return _pkey(sc.problem) + (float(sc.problem.gamma),
                                None if g is None else (np.asarray(g.x0).tobytes(), np.asarray(g.x_r).tobytes()))


def _gamma_T_memo(problem, rtol=None, near=None):
    """This module's gamma_T once per game; it stands in for gamma.py's gamma_horizon too."""
    k = _pkey(problem)
    if k not in _GT:
        _GT[k] = _REAL_GAMMA_T(problem, near=near)
    return _GT[k]


@pytest.fixture(autouse=True)
def memo_gamma_T(monkeypatch):
    monkeypatch.setattr(co, "gamma_horizon", _gamma_T_memo)
    monkeypatch.setattr(ci, "gamma_T", _gamma_T_memo)


def quantities(sc):
    """game_quantities, once per game."""
    k = _key(sc)
    if k not in _Q:
        _Q[k] = ci.game_quantities(sc)
    return _Q[k]


def truth(sc):
    """condition_truth of the unmutated module, once per game."""
    k = _key(sc)
    if k not in _TRUTH:
        _TRUTH[k] = co.condition_truth(sc)
    return _TRUTH[k]


#: conditions.py with its truth computed once per game
CACHED = SimpleNamespace(condition_truth=truth, check_conditions=co.check_conditions)


def test_gamma_star_K_norm_and_gamma_T_agree_with_the_ground_truth():
    from rrtqx_verify.truth.riccati import conjugate_point

    sc = load_scenario("rover-di-game")
    q, tt = quantities(sc), truth(sc)
    assert abs(q.gamma_star - tt.g_star) <= ci.RTOL * tt.g_star
    assert abs(q.K_norm - tt.K_norm) <= ci.RTOL * tt.K_norm
    p = sc.problem
    assert conjugate_point(p.with_(gamma=q.gamma_T * (1 + ci.RTOL))) is None
    assert conjugate_point(p.with_(gamma=q.gamma_T * (1 - ci.RTOL))) is not None


def test_gamma_star_below_which_qz_returns_a_non_solution():
    """Random game 6 of randomgames: just below gamma* (2.16576) scipy's CARE returns a P >= 0 whose
    closed loop is Hurwitz but which leaves a residual of 1e-3 (the Hamiltonian has imaginary-axis
    eigenvalues); without the residual test gamma* came out 5e-5 low."""
    from rrtqx.problem import GameProblem
    from rrtqx_verify.truth.gamma import gamma_star_hamiltonian

    p = GameProblem(
        A=[[-0.8073404931736485, 0.06136054646356859, 0.13843485257707216],
           [-0.12419551012678233, -0.6088928105659202, -0.5247451002849355],
           [0.6940212115497271, -0.020868973789120043, -0.46226791250991117]],
        B=[[-0.205340573959444, -0.3102078265129412], [0.16912023895370726, 0.13908100080227134],
           [-0.2519625507906586, -0.21258555946063515]],
        F=[[-0.02607383754457069, 1.3837097563119558], [-0.9058431408224087, -0.8163147296909071],
           [0.08130305629403443, 0.2814308365081419]],
        M=[[1.488285055232978, -0.738696285601747, 0.029720576088446426],
           [-0.738696285601747, 0.7700519524208804, 0.18605533067661603],
           [0.029720576088446426, 0.18605533067661603, 0.48958236424690427]],
        R=[[0.9275902585396074, 0.05681146610554965], [0.05681146610554965, 0.4568556467962392]],
        gamma=4.6678045575921665,
        P_T=[[0.28366531366418607, 0.2139461990535273, 0.07103945230851665],
             [0.2139461990535273, 0.7922228061797123, 0.02844706352260035],
             [0.07103945230851665, 0.02844706352260035, 0.6386112133255785]],
        T=3.7481605499832975, check_assumption=False)
    ref = gamma_star_hamiltonian(p)
    assert abs(ci.gamma_star(p) - ref) <= ci.RTOL * ref
    assert not ci._gare_stabilizing(p, 2.16572)


@pytest.mark.parametrize("name", ["rover-di-game", "paper-vi-a", "paper-vi-b-game"])
def test_every_verdict_and_margin_agrees_on_presets_random_constants_and_both_sides(name):
    sc = load_scenario(name)
    if name == "paper-vi-b-game":  # (41) stops being positive at beta = 0.98: both sides are cases
        labels = [lab for lab, _ in ci.constant_cases(quantities(sc), dict(alpha_a=0.8, alpha_c=90.0, alpha_d=3.0,
                                                                              beta=0.9, L=10.0, L1=2.5),
                                                       np.random.default_rng(0), n_random=0)]
        assert {"beta.inside", "beta.outside"} <= set(labels)
    r = ci.compare_scenario(CACHED, sc, np.random.default_rng(1), n_random=30, quantities=quantities)
    assert r["reasons"] == [] and r["worst"] <= 1.0, r["reasons"][:3]
    assert r["cases"] >= 40  # 1 + 2 readings, 2 per bound, 30 random, 4 gamma cases
    assert r["margin_diff"] <= 2 * ci.RTOL


def test_the_cases_straddle_every_bound():
    """Just inside holds and just outside fails, for each constant (this module's verdicts, confirmed
    by conditions.py's through the agreement test)."""
    sc = load_scenario("rover-di-game")
    q = quantities(sc)
    base = dict(alpha_a=0.8, alpha_c=90.0, alpha_d=3.0, beta=0.9, L=10.0, L1=2.5)
    ids = {"L1": "eq42.L1", "alpha_a": "eq43.alpha_a", "alpha_c": "eq43.alpha_c", "alpha_d": "eq42.alpha_d", "L": "fact1.L",
           "beta": "eq41.positive"}
    seen = set()
    for label, c in ci.constant_cases(q, base, np.random.default_rng(0), n_random=0):
        if label == "scenario":
            continue
        const, side = label.split(".")
        v = {x.id: x for x in ci.evaluate(q, **c)}[ids[const]]
        assert v.holds == (side == "inside"), (label, v)
        if side == "zero":  # 0 < alpha fails, the upper bound holds
            assert v.margin > 0
            continue
        assert abs(abs(v.margin) - ci.STEP) < 2 * ci.STEP
        seen.add(const)
    assert seen == set(ids) - {"beta"}  # (41) is positive at every beta < 1 on rover-di-game


def test_the_spread_game_has_distinct_eigenvalues_and_agrees():
    sc = ci.spread_variant(load_scenario("rover-di-game"), np.random.default_rng(0))
    q = quantities(sc)
    assert q.lmax_R > 2 * q.lmin_R and np.ptp(np.linalg.eigvalsh(sc.problem.M)) > 1.0
    r = ci.compare_scenario(CACHED, sc, np.random.default_rng(2), n_random=20, quantities=quantities)
    assert r["reasons"] == [], r["reasons"][:3]


def test_gains_suggest_constants_satisfy_the_independent_conditions(capsys):
    from rrtqx_verify.cli import main

    sc = load_scenario("rover-di-game")
    code = main(["gains", "rover-di-game", "--suggest", "--json"])
    out = json.loads(capsys.readouterr().out)
    new = tomllib.loads(out["toml"])  # what a person pastes into the scenario
    c = {**new["learning"], **new["trigger"]}
    mine = ci.evaluate(quantities(sc), **{k: c[k] for k in ("alpha_a", "alpha_c", "alpha_d", "beta", "L", "L1")})
    assert len(mine) == 9 and all(v.holds for v in mine), [v for v in mine if not v.holds]
    assert min(v.margin for v in mine if v.id.startswith(("eq42", "eq43.alpha_a"))) > 0.1  # placed inside, not on a bound
    worst, reasons = ci.disagreements([co.Condition(**d) for d in out["conditions"]], mine)
    assert reasons == [] and code == 0, reasons


def test_the_lower_bounds_0_lt_alpha_enter_the_verdict():
    """(42) and (43) print 0 < alpha_d and 0 < alpha_a; conditions.py once checked the upper bounds only."""
    sc = load_scenario("rover-di-game")
    for name, cid in (("alpha_a", "eq43.alpha_a"), ("alpha_d", "eq42.alpha_d")):
        bad = dataclasses.replace(sc, learning=dataclasses.replace(sc.learning, **{name: 0.0}))
        c = {x.id: x for x in co.check_conditions(bad, truth=truth(sc))}[cid]
        assert c.margin > 0 and not c.holds


# ---------------------------------------------------------------------------------------------------------
# Named mutants of conditions.py: (old text, new text, where it is caught)

MUTANTS = {
    "eq43.alpha_a_bound_looser": ("lr.alpha_a, (8 * lmaxR - 2) / (lmaxR + 2)", "lr.alpha_a, (9 * lmaxR - 2) / (lmaxR + 2)"),
    "eq43.R_threshold_lowered": ('"lambda_max(R) > 0.25", 0.25, lmaxR', '"lambda_max(R) > 0.25", 0.2, lmaxR'),
    "eq43.alpha_c_ratio_dropped": ("ratio * lr.alpha_a, lr.alpha_c", "lr.alpha_a, lr.alpha_c"),
    "eq42.L1_lmin_R_for_lmax_R": ("else math.inf, lM / lmaxR", "else math.inf, lM / lminR"),
    "eq42.alpha_d_numerator_sign": ("num = b2 * lM - 2 * lmaxR * tr.L1**2", "num = b2 * lM + 2 * lmaxR * tr.L1**2"),
    "eq42.alpha_d_gamma_squared_dropped": ("qdd_inv = -1.0 / tt.gamma**2", "qdd_inv = -1.0 / tt.gamma"),
    "truth.lmax_R_is_lmin": ("lmax_R=float(wR[-1])", "lmax_R=float(wR[0])"),
    "truth.lmin_M_is_lmax": ("lmin_M=float(np.linalg.eigvalsh(p.M)[0])", "lmin_M=float(np.linalg.eigvalsh(p.M)[-1])"),
    "gamma.star_inverted": ("tt.g_star, tt.gamma, strict=False, greater=True", "tt.gamma, tt.g_star, strict=False, greater=True"),
    "gamma.horizon_inverted": ("tt.g_T, tt.gamma, strict=False, greater=True", "tt.gamma, tt.g_T, strict=False, greater=True"),
    "fact1.frobenius_for_spectral_norm": ("Kn = max(float(np.linalg.norm(sol.K_at(t), 2)) for t in sol.t)\n    if scenario",
                                          "Kn = max(float(np.linalg.norm(sol.K_at(t))) for t in sol.t)\n    if scenario"),
    "eq41.disturbance_sign": ("- tt.gamma**2 * np.einsum", "+ tt.gamma**2 * np.einsum"),
    "eq41.lmax_R_for_lmin_R": ("+ lminR * np.einsum", "+ lmaxR * np.einsum"),
    "eq42_43.lower_bound_0_lt_alpha_dropped": ("c.holds = bool(c.holds and alpha > 0)", "c.holds = bool(c.holds)"),
}


def _mutant(tmp_path: Path, name: str, monkeypatch):
    """A copy of conditions.py with one edit, imported under another name."""
    old, new = MUTANTS[name]
    src = Path(co.__file__).read_text()
    assert src.count(old) == 1, (name, src.count(old))
    path = tmp_path / f"conditions_mutant_{name.replace('.', '_')}.py"
    path.write_text(src.replace(old, new))
    spec = importlib.util.spec_from_file_location(path.stem, path)
    mod = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, path.stem, mod)  # its dataclasses look their module up
    spec.loader.exec_module(mod)
    mod.gamma_horizon = _gamma_T_memo  # gamma.py is not mutated
    if "truth." not in name and "fact1." not in name:  # the edit is in check_conditions: its truth is unchanged
        mod.condition_truth = lambda s: truth(s)
    return mod


def test_the_unmutated_module_passes_the_check():
    chk = ci.conditions_check(load_scenario("rover-di-game"), n_random=5, conditions=CACHED, quantities=quantities)
    assert chk.verdict == "PASS" and chk.kind == "toolbox", chk.evidence


@pytest.mark.parametrize("name", sorted(MUTANTS))
def test_each_mutant_of_conditions_py_fails_the_check(name, tmp_path, monkeypatch):
    sc = load_scenario("rover-di-game")
    chk = ci.conditions_check(sc, n_random=5, conditions=_mutant(tmp_path, name, monkeypatch), quantities=quantities)
    assert chk.verdict == "FAIL", (name, chk.evidence)
    assert "\n" not in chk.evidence and "first:" in chk.evidence


def test_a_disagreement_fails_the_report_with_a_one_line_reason(monkeypatch):
    """The report's section on a conditions.py whose bound of (43) prints 10 % looser."""
    from rrtqx_verify.report.model import Context, Report
    from rrtqx_verify.report.sections import conditions_independent as section

    real = co.check_conditions

    def looser(*a, **kw):
        out = real(*a, **kw)
        for c in out:
            if c.id == "eq43.alpha_a":
                c.rhs *= 1.1
        return out

    monkeypatch.setattr(co, "check_conditions", looser)
    monkeypatch.setattr(co, "condition_truth", truth)
    monkeypatch.setattr(ci, "game_quantities", quantities)
    rep = Report(mode="quick", seed=0)
    section.run(rep, Context(), "paper-vi-a")
    assert [c.id for c in rep.failed] == ["conditions.independent.paper-vi-a"]
    ev = rep.failed[0].evidence
    assert "\n" not in ev and "eq43.alpha_a: rhs" in ev, ev


def _placed_inside(sc, sug):
    """Each suggested constant where suggest_constants places it, by the printed bounds at the suggestion's own
    beta and L1 (ci's eigenvalues): L1^2, alpha_a and alpha_d in [t cap, (1 - t) cap] with t = the margin,
    and alpha_c = max(the scenario's, ratio alpha_a / (1 - t))."""
    q, t, rel = quantities(sc), sug["margin"], 1e-5
    b2, s = sug["beta"] ** 2, sug["L1"] ** 2
    s_cap = q.lmin_M * b2 / (2.0 * q.lmax_R)
    a_cap = (8.0 * q.lmax_R - 2.0) / (q.lmax_R + 2.0)
    d_lo, d_hi = t * b2 * q.lmin_M * q.gamma**2, (1 - t) * (b2 * q.lmin_M - 2.0 * q.lmax_R * s) * q.gamma**2
    # six significant digits move a constant by at most 1e-5 of itself, and L1^2 by twice that
    for v, lo, hi, r in ((s, t * s_cap, (1 - t) * s_cap, 2 * rel), (sug["alpha_a"], t * a_cap, (1 - t) * a_cap, rel),
                         (sug["alpha_d"], d_lo, d_hi, rel)):
        assert lo * (1 - r) <= v <= hi * (1 + r), (v, lo, hi)
    floor_c = co.ALPHA_RATIO * sug["alpha_a"] / (1 - t)
    assert sug["alpha_c"] == pytest.approx(max(sc.learning.alpha_c, floor_c), rel=rel)
    assert sug["alpha_c"] >= max(sc.learning.alpha_c, floor_c)  # rounded up: never below its floor
    mine = ci.evaluate(q, **{k: sug[k] for k in ("alpha_a", "alpha_c", "alpha_d", "beta", "L", "L1")})
    assert all(v.holds for v in mine), [v for v in mine if not v.holds]


@pytest.mark.parametrize("spread, beta", [(False, None), (True, None), (False, 0.8)])
def test_suggested_constants_lie_where_the_program_places_them(spread, beta):
    """On rover-di-game, on a variant whose M and R have spread eigenvalues (so lambda_max(R) is not
    any eigenvalue) and at another fixed beta (beta^2 and beta / 2 differ there), with the scenario's
    alpha_c large (kept) and small (the floor ratio alpha_a / (1 - t))."""
    sc = load_scenario("rover-di-game")
    if spread:
        sc = ci.spread_variant(sc, np.random.default_rng(0))
    if beta is not None:
        sc = dataclasses.replace(sc, trigger=dataclasses.replace(sc.trigger, beta=beta))
    for alpha_c in (90.0, 1e-3):
        s2 = dataclasses.replace(sc, learning=dataclasses.replace(sc.learning, alpha_c=alpha_c))
        sug = co.suggest_constants(s2)
        assert sug["beta"] == sc.trigger.beta and sug["margin"] > 0.1
        _placed_inside(s2, sug)


def test_a_free_beta_is_raised_to_its_upper_end():
    """beta_fixed=False: beta is a variable in [0.05, 0.99] and the program maximises it."""
    sc = load_scenario("rover-di-game")
    sug = co.suggest_constants(sc, beta_fixed=False)
    assert 0.98999 <= sug["beta"] <= 0.99 and sug["beta"] != sc.trigger.beta  # 0.99 to six digits, rounded down
    _placed_inside(sc, sug)


def test_the_margins_of_the_fixed_beta_program_are_the_golden_section():
    """With beta fixed, L1^2 in [t S, (1 - t) S] and alpha_d below (1 - t)(beta^2 lmin(M) - 2 lmax(R) L1^2) gamma^2
    but above t beta^2 lmin(M) gamma^2 are feasible together iff (1 - t)^2 >= t: the largest margin is
    (3 - sqrt 5) / 2 whatever the game (alpha_a's interval needs only t <= 1/2)."""
    for sc in (load_scenario("rover-di-game"), ci.spread_variant(load_scenario("rover-di-game"), np.random.default_rng(1))):
        assert co.suggest_constants(sc)["margin"] == pytest.approx((3 - 5 ** 0.5) / 2, abs=1e-6)


def test_conditions_at_beta_zero_fail_without_dividing_by_zero():
    sc = load_scenario("rover-di-game")
    sc = dataclasses.replace(sc, trigger=dataclasses.replace(sc.trigger, beta=0.0))
    got = {c.id: c for c in co.check_conditions(sc)}
    assert not got["eq42.L1"].holds and got["eq42.L1"].rhs == math.inf and got["eq42.L1"].margin is None


def test_a_quarter_lambda_max_r_has_no_alpha_a():
    """lambda_max(R) = 0.25 exactly: the cap (8 lmax(R) - 2) / (lmax(R) + 2) of (43) is 0, nothing to suggest."""
    sc = load_scenario("rover-di-game")
    sc = dataclasses.replace(sc, problem=sc.problem.with_(R=0.25 * np.eye(sc.problem.m)))
    with pytest.raises(ParameterError, match="cost.R"):
        co.suggest_constants(sc)


def test_the_threshold_margin_does_not_depend_on_the_state_scale():
    """(41)'s numerator and ||x||^2 are both quadratic along the linear saddle-point trajectory: the worst
    ratio is the same from a start a hundred times closer to the reference."""
    sc = load_scenario("rover-di-game")
    g = sc.game
    near = dataclasses.replace(sc, game=dataclasses.replace(g, x0=g.x_r + 1e-2 * (g.x0 - g.x_r)))
    a, b = ({c.id: c for c in co.check_conditions(s_)}["eq41.positive"] for s_ in (sc, near))
    assert a.lhs == pytest.approx(b.lhs, rel=1e-9) and a.margin == pytest.approx(b.margin, rel=1e-9) and a.holds == b.holds


def test_a_suggested_constant_has_six_digits_on_its_safe_side():
    """``_round6``: six significant digits, never above the value rounded down nor below it rounded up (also
    just under a six-digit boundary, where the 1e-12 nudge must go the safe way), within two units of the sixth
    digit; zero and infinities are returned as they are."""
    rng = np.random.default_rng(0)
    vals = list(10.0 ** rng.uniform(-8, 8, 300) * rng.choice((-1.0, 1.0), 300)) + [1.23456 - 1e-13, 1.23456 + 1e-13]
    for v in vals:
        for down in (True, False):
            r = co._round6(v, down)
            assert (r <= v) if down else (r >= v), (v, down, r)
            assert abs(r - v) <= 2e-5 * abs(v)
            assert float(f"{r:.6g}") == r, (v, r)  # six significant digits, as TOML reads it back
    assert co._round6(0.0, True) == 0.0 and co._round6(math.inf, False) == math.inf


def test_a_condition_without_a_number_fails_and_an_equality_holds_where_it_may():
    """``_cond``: a missing side (None) or a non-finite one fails with no margin; ``<=`` holds at equality and
    ``<`` does not."""
    for small, large in ((None, 1.0), (1.0, None), (None, None), (math.nan, 1.0), (1.0, math.inf)):
        c = co._cond("x", "ref", "claim", small, large)
        assert not c.holds and c.margin is None
    assert co._cond("x", "ref", "claim", 2.0, 2.0, strict=False).holds
    assert not co._cond("x", "ref", "claim", 2.0, 2.0, strict=True).holds


def test_the_models_truth_is_computed_once_and_cannot_be_changed():
    """A ConditionTruth is shared by every check of a game: it is frozen."""
    truth = co.condition_truth(load_scenario("rover-di-game"))
    with pytest.raises(dataclasses.FrozenInstanceError):
        truth.g_star = 0.0


def test_alpha_a_lies_inside_its_interval_when_its_cap_exceeds_one():
    """lambda_max(R) = 100: (43)'s cap (8 * 100 - 2) / 102 = 7.8, so alpha_a's interval [t cap, (1 - t) cap] is
    far from [t, (1 - t) cap] (a lower end read as t alone); the game keeps a saddle point at gamma = 30.
    Its suggested L is 1.1 ||K||, below 1 here, rounded up to six digits."""
    sc = load_scenario("rover-di-game")
    sc = dataclasses.replace(sc, problem=sc.problem.with_(R=100.0 * np.eye(sc.problem.m), gamma=30.0))
    sug = co.suggest_constants(sc)
    _placed_inside(sc, sug)
    kn = co.condition_truth(sc).K_norm
    assert 1.1 * kn < 0.9 and sug["L"] == co._round6(1.1 * kn, down=False) and sug["L"] >= 1.1 * kn


def test_no_constants_names_the_fixed_beta(monkeypatch):
    """A program the solver cannot solve at t = 0 leaves nothing to suggest: the error says so and names the
    fixed beta it was solved at (none when beta is free)."""
    import cvxpy as cp

    def fails(self, *args, **kwargs):
        raise cp.error.SolverError("stand-in")

    monkeypatch.setattr(cp.Problem, "solve", fails)
    sc = load_scenario("rover-di-game")
    with pytest.raises(ParameterError, match=r"no constants satisfy \(42\)-\(43\) with beta = 0\.9$"):
        co.suggest_constants(sc)
    with pytest.raises(ParameterError, match=r"no constants satisfy \(42\)-\(43\)$"):
        co.suggest_constants(sc, beta_fixed=False)


def test_alpha_d_scales_with_one_over_eta():
    """(43)'s interval of alpha_d is gamma^2 / eta times one that eta leaves alone, and eta enters nothing else:
    at eta = 2 the suggested alpha_d is half the one at eta = 1 (to the six digits of each), the rest the same."""
    sc = load_scenario("rover-di-game")
    one, two = co.suggest_constants(sc), co.suggest_constants(sc, eta=2.0)
    assert two["alpha_d"] == pytest.approx(one["alpha_d"] / 2.0, rel=2e-5)
    assert all(two[k] == pytest.approx(one[k], rel=2e-5) for k in ("L1", "alpha_a", "beta", "L", "margin"))
