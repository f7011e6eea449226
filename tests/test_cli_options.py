"""Every option of both commands: help text, a validated type, one metavariable per meaning, and bad
numbers refused with exit 2 and one line naming the option (never a traceback or a crashed check)."""

from __future__ import annotations

import argparse

import pytest

from rrtqx import cli as rrtqx_cli
from rrtqx._cli import NUMBER_TYPES
from rrtqx_verify import cli as verify_cli

PARSERS = {"rrtqx": rrtqx_cli, "rrtqx-verify": verify_cli}

#: The metavariable of each option that appears in several subcommands: one word, one meaning.
METAVARS = {"--plot": "FILE.png", "--seed": "S", "--workers": "W", "--scheduler": "ADDRESS"}


def _options():
    """(command, subcommand, action) of every option of every subcommand."""
    out = []
    for prog, mod in PARSERS.items():
        parser = mod.build_parser()
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        for name, sp in sub.choices.items():
            for act in sp._actions:
                if isinstance(act, (argparse._HelpAction, argparse._VersionAction)):
                    continue
                out.append((prog, name, act))
    return out


OPTIONS = _options()


def _id(o):
    return f"{o[0]} {o[1]} {'/'.join(o[2].option_strings) or o[2].dest}"


@pytest.mark.parametrize("opt", OPTIONS, ids=_id)
def test_every_option_has_help(opt):
    assert opt[2].help and opt[2].help.strip(), f"{_id(opt)} has no help text"


@pytest.mark.parametrize("opt", [o for o in OPTIONS if o[2].type is not None], ids=_id)
def test_every_numeric_option_has_a_validated_type(opt):
    assert opt[2].type in NUMBER_TYPES, f"{_id(opt)} takes {opt[2].type!r}, not one of rrtqx._cli's number types"


def test_the_walk_sees_every_subcommand():
    subs = {(p, s) for p, s, _ in OPTIONS}
    assert {("rrtqx", "plan"), ("rrtqx", "montecarlo"), ("rrtqx", "sweep"), ("rrtqx-verify", "learn"),
            ("rrtqx-verify", "tune"), ("rrtqx-verify", "report"), ("rrtqx-verify", "proofs")} <= subs
    assert len(OPTIONS) > 100


@pytest.mark.parametrize("flag, metavar", sorted(METAVARS.items()))
def test_one_metavariable_per_meaning(flag, metavar):
    seen = {_id(o): o[2].metavar for o in OPTIONS if flag in o[2].option_strings}
    assert seen and all(m == metavar for m in seen.values()), seen


def test_trials_means_navigations_and_tune_draws_candidates():
    tune = [o for o in OPTIONS if o[:2] == ("rrtqx-verify", "tune")]
    assert not any("--trials" in o[2].option_strings for o in tune)
    assert any("--candidates" in o[2].option_strings for o in tune)
    for o in OPTIONS:
        if "--trials" in o[2].option_strings:
            assert "navigation" in o[2].help, _id(o)


def _minimal(prog, sub):
    """Arguments that make ``sub`` parse apart from the option under test."""
    return {("rrtqx", "plan"): ["w.json", "--start", "0", "0", "--goal", "1", "1", "--samples", "5"],
            ("rrtqx", "montecarlo"): ["rover-di", "--trials", "1"], ("rrtqx", "sweep"): ["fig5"],
            ("rrtqx-verify", "proofs"): [], ("rrtqx-verify", "report"): []}.get((prog, sub), ["rover-di-game"])


SEEDED = [(p, s) for p, s, a in OPTIONS if "--seed" in a.option_strings]


@pytest.mark.parametrize("prog, sub", SEEDED, ids=[f"{p} {s}" for p, s in SEEDED])
@pytest.mark.parametrize("value", ["-1", "1.5", "x"])
def test_a_bad_seed_is_exit_2_naming_it(capsys, prog, sub, value):
    rc = PARSERS[prog].main([sub, *_minimal(prog, sub), "--seed", value])
    out, err = capsys.readouterr()
    assert rc == 2 and out == ""
    assert "--seed" in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


POSITIVE = [(p, s, a.option_strings[0]) for p, s, a in OPTIONS if a.type is not None and a.type.__name__ == "positive"]


@pytest.mark.parametrize("prog, sub, flag", POSITIVE, ids=[" ".join(x) for x in POSITIVE])
@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf"])
def test_a_positive_number_refuses_zero_negative_and_non_finite(capsys, prog, sub, flag, value):
    rc = PARSERS[prog].main([sub, *_minimal(prog, sub), flag, value])
    out, err = capsys.readouterr()
    assert rc == 2 and flag in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize("argv", [["gains", "rover-di-game", "--eta", "0"], ["gains", "rover-di-game", "--eta", "nan"],
                                  ["gains", "rover-di-game", "--free-beta"], ["learn", "rover-di-game", "--seed", "-1"],
                                  ["proofs", "--seed", "-5"], ["report", "--sections", "parameter_selection"]])
def test_the_reported_bad_values_are_usage_errors(capsys, argv):
    rc = verify_cli.main(argv)
    out, err = capsys.readouterr()
    assert rc == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert next(a for a in argv if a.startswith("--")) in err
