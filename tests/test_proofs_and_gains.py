"""The verification wing: proofs checks can pass and can fail; gains and --suggest."""

from __future__ import annotations

import json

import pytest

from proofs_checks import fixedpoint, lemma1, lemma2
from proofs_checks.registry import REGISTRY
from rrtqx.scenario import load_scenario
from rrtqx_verify.cli import main
from rrtqx_verify.truth.conditions import check_conditions


def test_registry_covers_the_claims():
    ids = {e.id for e in REGISTRY}
    for needed in ("theorem1", "fact1", "lemma1", "lemma2", "theorem2", "theorem3", "remark2", "remark5", "zeno",
                   "fixedpoint.critic", "fixedpoint.control_actor", "fixedpoint.disturbance_actor"):
        assert needed in ids


def test_identities_pass():
    assert lemma1.check().verdict == "PASS"
    assert lemma2.check().verdict == "PASS"


def test_flipped_sign_makes_the_fixed_point_checks_fail():
    assert fixedpoint.check_control_actor().verdict == "PASS"
    assert fixedpoint.check_disturbance_actor().verdict == "PASS"
    # the paper's critic law does not hold the truth (a finding, reported as FAIL)
    assert fixedpoint.check_critic().verdict == "FAIL"


def test_proofs_cli_json(capsys):
    rc = main(["proofs", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc in (0, 1)
    assert len(d["checks"]) == len(REGISTRY)
    for c in d["checks"]:
        assert set(c) >= {"id", "reference", "claim", "measured", "threshold", "verdict", "evidence"}
        assert c["verdict"] in ("PASS", "WARN", "FAIL")
    assert rc == (1 if d["summary"]["FAIL"] else 0)


@pytest.mark.parametrize("name", ["paper-vi-a", "paper-vi-b"])
def test_gains_json_lists_every_condition(name, capsys):
    rc = main(["gains", name, "--json"])
    d = json.loads(capsys.readouterr().out)
    ids = {c["id"] for c in d["conditions"]}
    assert {"eq42.L1", "eq42.alpha_d", "eq43.alpha_a", "eq43.R", "eq43.alpha_c", "gamma.star", "gamma.horizon",
            "fact1.L"} <= ids
    for c in d["conditions"]:
        assert set(c) >= {"id", "reference", "lhs", "rhs", "margin", "holds"}
    assert rc == (0 if all(c["holds"] for c in d["conditions"]) else 1)
    if name == "paper-vi-a":
        assert rc == 1  # gamma = 0.1 < gamma_T and alpha_d = 3 above the (42) bound


def test_suggest_returns_constants_gains_accepts(tmp_path, capsys):
    rc = main(["gains", "paper-vi-b", "--suggest", "--json"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and d["all_hold"]
    # paste the snippet into a scenario file and check it with gains
    text = (load_scenario("paper-vi-b").source and
            __import__("importlib.resources").resources.files("rrtqx.presets").joinpath("paper-vi-b.toml").read_text())
    head = text.split("[learning]")[0]
    tail = text.split("[navigation]")[1]
    f = tmp_path / "tuned.toml"
    f.write_text(head + d["toml"] + "\n[navigation]" + tail)
    assert main(["gains", str(f), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["all_hold"]


def test_alpha_d_reading_moves_the_verdict():
    sc = load_scenario("paper-vi-b")
    by = {r: {c.id: c.holds for c in check_conditions(sc, alpha_d_reading=r)} for r in ("magnitude", "as_printed")}
    assert by["magnitude"]["eq42.alpha_d"] and not by["as_printed"]["eq42.alpha_d"]
    assert not {c.id: c.holds for c in check_conditions(sc, eta=1e3)}["eq42.alpha_d"]


def test_a_reading_built_at_run_time_is_that_reading():
    """A reading given on the command line is a string built at run time: the same verdicts as the literal."""
    sc = load_scenario("paper-vi-b")
    for r in ("magnitude", "as_printed"):
        built = "".join(list(r))
        assert built is not r
        lit = [(c.id, c.holds, c.lhs, c.rhs) for c in check_conditions(sc, alpha_d_reading=r)]
        assert [(c.id, c.holds, c.lhs, c.rhs) for c in check_conditions(sc, alpha_d_reading=built)] == lit
