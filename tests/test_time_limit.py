"""Time limits: a hung section is a named FAIL, limits nest, and a process pool is stopped at once."""

from __future__ import annotations

import time

import pytest

from rrtqx._timelimit import time_limit
from rrtqx.experiments.executors import map_tasks


def _sleep(s):
    time.sleep(s)
    return s


def test_a_block_past_its_limit_raises():
    with pytest.raises(TimeoutError, match="the thing ran longer than 0.2 s"):
        with time_limit(0.2, "the thing"):
            time.sleep(2)


def test_limits_nest_and_the_outer_one_survives_the_inner():
    t0 = time.monotonic()
    with pytest.raises(TimeoutError, match="outer"):
        with time_limit(0.6, "outer"):
            with time_limit(5, "inner"):
                time.sleep(0.1)
            time.sleep(3)
    assert time.monotonic() - t0 < 1.5


def test_a_process_pool_is_stopped_when_its_caller_times_out():
    t0 = time.monotonic()
    with pytest.raises(TimeoutError):
        with time_limit(3, "pool"):
            map_tasks(_sleep, [60, 60], executor="process", workers=2)
    assert time.monotonic() - t0 < 10


def test_a_hung_report_section_is_a_named_fail(monkeypatch):
    from rrtqx_verify.report import registry
    from rrtqx_verify.report.build import build_report
    from rrtqx_verify.report.sections import planner

    monkeypatch.setitem(registry.SECTION_TIME_LIMIT, "quick", 0.3)
    monkeypatch.setattr(planner, "run", lambda rep, ctx: time.sleep(5))
    rep = build_report("quick", 0, sections=("planner",))
    fails = [c for c in rep.checks if c.verdict == "FAIL"]
    assert [c.id for c in fails] == ["report.planner"] and "ran longer than 0.3 s" in fails[0].evidence
