"""Scenarios: TOML files (or built-in presets) validated strictly into dataclasses.

A scenario holds the game of the paper and everything a run needs around it. The tables
``[system]`` (keys ``A``, ``B``, ``F``) and ``[cost]`` (keys ``M``, ``R``, ``gamma``, ``P_T``,
``horizon``) are required; the others are optional:

``[game]``
    One boundary-value problem: ``x0``, ``x_r`` (length-n vectors), ``dt`` (simulation step,
    default 1e-3 s).
``[disturbance]``
    ``kind`` in ``"zero"``, ``"sine"`` (``amplitude * sin(frequency * t + phase)`` on every
    disturbance channel), ``"uniform"`` (bounded random, piecewise constant over ``hold`` seconds,
    uniform in ``[-amplitude, amplitude]``), ``"bandlimited"`` (random sines up to ``bandwidth``
    rad/s), ``"bangbang"`` (``+-amplitude`` redrawn every ``hold`` seconds) or ``"replay"`` (the
    recorded signal of ``file``, a path relative to the scenario file); ``bound``, the admissible set
    ``|d_i| <= bound`` (default: the amplitude), which the amplitude may not exceed
    (:mod:`rrtqx.sim.disturbance`).
``[sensing]``
    What the robot measures (:mod:`rrtqx.sim.sensing`): ``noise_std`` (one number, or one per
    state, in the state's units; default 0, exact measurements) and ``noise_bandwidth`` (Hz; white
    noise when absent, first-order low-pass coloured noise of the same std when given). The plant
    runs on the true state; the learner and the navigation see only ``x + v``.
``[actuation]``
    ``u_max`` (each applied input is clipped to ``|u_i| <= u_max``; no limit when absent) and
    ``delay_steps`` (the input applied at sample k is the one commanded at ``k - delay_steps``;
    default 0). The learner sees the input that was applied.
``[plant]``
    One nonlinear option of the simulated plant: ``drag`` (quadratic drag ``-drag |v_i| v_i`` added
    to the derivative of each velocity state; default 0, the linear plant (1)) and ``drag_states``
    (0-based indices of the velocity states; default the second half of an even-sized state).
``[learning]``
    Learning-rate constants of (35)-(37): ``alpha_c``, ``alpha_a``, ``alpha_d``, the Bellman
    window ``bellman_window`` (Delta t of (26), seconds), ``learner`` (``"paper"`` or
    ``"consistent"``), ``time_basis`` (the learner's time basis: ``"constant"`` or ``"legendre:K"``
    for the paper's learner, ``"hat:N"`` for the consistent one; empty, the default, is the
    learner's own default) and ``probe_scale`` (the consistent learner's initial probe amplitude
    as a fraction of the cost-balanced one, :mod:`rrtqx.learning.excitation`; default 0.01).
``[trigger]``
    Event-trigger constants of (41): ``beta`` in [0, 1), Lipschitz constants ``L`` and ``L1``,
    ``upper_bar`` (the fraction of the threshold that fires an event; 0.95 in VI-A) and ``dwell``
    (seconds: no event sooner than this after the previous one; 0 is (41) as printed; absent,
    the learner's default: 8 samples for the consistent learner, 0 for the paper's; see
    :mod:`rrtqx.learning.trigger`).
``[navigation]``
    ``start``, ``goal`` (length-n states), the admissible window ``rho`` in (0, 1) and the
    ``perception_radius``; the simulation of Algorithm 1 (:mod:`rrtqx.navigation`): ``dt``
    (plant and learner step, default 0.01 s), ``max_time`` (simulated seconds before a run is
    declared failed, default 600), ``init_scale`` (std of the random initial weights drawn per
    BVP, default 0.1), ``keep_weights`` (carry the weights over from one BVP to the next instead
    of fresh random ones; default false), ``dynamics`` (``"error"``: the paper's (1) per BVP,
    default; ``"absolute"``: ``x' = A x + B u + F d``), ``perception_period`` (seconds between
    perception updates, default 0.1).
``[world]``
    The random forest of :mod:`rrtqx.sim.world`: ``bounds`` (2x2), ``trees`` (number of convex
    polygons), ``tree_radius`` ``[lo, hi]``, ``tree_vertices`` ``[lo, hi]``, ``min_gap`` (free
    distance between trees), ``clear_radius`` (no tree this close to start or goal),
    ``endpoint_jitter`` (Monte-Carlo trials move start and goal by up to this much),
    ``dynamic`` (``"static"``, ``"vanish"`` or ``"move"``), ``dynamic_fraction``,
    ``mean_present``, ``mean_absent`` (mean holding times of the random schedules, seconds)
    and ``move_distance``.  ``kind = "city"`` draws a 3-D city of box buildings instead
    (:mod:`rrtqx.sim.city`): ``bounds`` (3x2), ``blocks`` (per side), ``street_width``,
    ``building_height`` ``[lo, hi]``, ``footprint_fill`` ``[lo, hi]`` (fractions of a block's free
    side) and ``clear_radius``; the navigation's first three state components are then positions.
``[planner]``
    RRT^X and the augmentation (8): ``delta``, ``epsilon``, ``initial_nodes`` (grown before the
    rover moves), ``samples_per_second`` (samples drawn per simulated second while moving),
    ``p_kin`` (vertices of the polygon that replaces the disc of (8)), ``augmentation_step``
    (the augmentation radius is D_rob^kin rounded up to a multiple of this) and
    ``augmentation_margin`` (added to the radius; 0 is the paper's (8)) and ``augmentation``
    (true, the default: the trees are inflated by the robot radius plus D_rob^kin as in (8); false:
    by the robot radius only, D_rob^kin still measured and reported but not added; the switch the
    falsifier uses to show what the augmentation buys).

Every unknown key is an error naming it, every missing required key is an error naming it,
and every value is checked for type, shape and range (:class:`rrtqx.errors.ScenarioError`,
whose message starts with the file and the dotted key).
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from rrtqx.errors import RrtqxError, ScenarioError
from rrtqx.problem import GameProblem

__all__ = [
    "Scenario",
    "GameSpec",
    "DisturbanceSpec",
    "SensingSpec",
    "ActuationSpec",
    "PlantSpec",
    "LearningSpec",
    "TriggerSpec",
    "NavigationSpec",
    "WorldSpec",
    "PlannerSpec",
    "load_scenario",
    "parse_scenario",
    "list_presets",
]

_PRESET_PACKAGE = "rrtqx.presets"

# --------------------------------------------------------------------------------------
# value parsers: each takes (value, key) and returns the parsed value or raises _Bad
# --------------------------------------------------------------------------------------


class _Bad(Exception):
    """A value that does not fit; carries the message without the location prefix."""


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _matrix(value: Any) -> np.ndarray:
    if not isinstance(value, list) or not value:
        raise _Bad(f"expected a matrix as a non-empty list of rows; found {_typename(value)}")
    if not all(isinstance(r, list) for r in value):
        bad = next(i for i, r in enumerate(value) if not isinstance(r, list))
        raise _Bad(f"expected a matrix as a list of rows; row {bad + 1} is {_typename(value[bad])}")
    width = len(value[0])
    if width == 0:
        raise _Bad("expected non-empty rows; row 1 is empty")
    for i, row in enumerate(value):
        if len(row) != width:
            raise _Bad(f"ragged rows: row {i + 1} has {len(row)} entries, row 1 has {width}")
        for j, v in enumerate(row):
            if not _is_number(v):
                raise _Bad(f"expected real numbers; entry [{i + 1}, {j + 1}] is {_typename(v)} {v!r}")
    arr = np.array(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        i, j = (int(k) for k in np.argwhere(~np.isfinite(arr))[0])
        raise _Bad(f"expected finite entries; entry [{i + 1}, {j + 1}] is {arr[i, j]}")
    return arr


def _vector(value: Any) -> np.ndarray:
    if not isinstance(value, list) or not value:
        raise _Bad(f"expected a non-empty list of numbers; found {_typename(value)}")
    for i, v in enumerate(value):
        if not _is_number(v):
            raise _Bad(f"expected real numbers; entry {i + 1} is {_typename(v)} {v!r}")
    arr = np.array(value, dtype=float)
    if not np.all(np.isfinite(arr)):
        raise _Bad(f"expected finite entries; entry {int(np.argmax(~np.isfinite(arr))) + 1} is not finite")
    return arr


def _real(lo: float = -math.inf, hi: float = math.inf, lo_open: bool = False, hi_open: bool = False,
          what: str = "a real number") -> Callable[[Any], float]:
    def parse(value: Any) -> float:
        if not _is_number(value):
            raise _Bad(f"expected {what}; found {_typename(value)} {value!r}")
        v = float(value)
        if not math.isfinite(v):
            raise _Bad(f"expected {what}; found {v}")
        if v < lo or (lo_open and v == lo) or v > hi or (hi_open and v == hi):
            if math.isinf(hi):
                rng = f"{'>' if lo_open else '>='} {lo:g}"
            else:
                rng = f"in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
            raise _Bad(f"expected {what} {rng}; found {v:g}")
        return v
    return parse


def _choice(*options: str) -> Callable[[Any], str]:
    def parse(value: Any) -> str:
        if not isinstance(value, str) or value not in options:
            raise _Bad(f"expected one of {', '.join(repr(o) for o in options)}; found {value!r}")
        return value
    return parse


def _integer(lo: int = 0) -> Callable[[Any], int]:
    def parse(value: Any) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise _Bad(f"expected an integer >= {lo}; found {_typename(value)} {value!r}")
        if value < lo:
            raise _Bad(f"expected an integer >= {lo}; found {value}")
        return int(value)
    return parse


def _boolean(value: Any) -> bool:
    if not isinstance(value, bool):
        raise _Bad(f"expected true or false; found {_typename(value)} {value!r}")
    return value


def _range(integer: bool = False, lo: float = 0.0) -> Callable[[Any], tuple]:
    def parse(value: Any) -> tuple:
        if not isinstance(value, list) or len(value) != 2:
            raise _Bad(f"expected a pair [lo, hi]; found {_typename(value)} {value!r}")
        for v in value:
            if not _is_number(v) or (integer and not isinstance(v, int)) or not math.isfinite(v):
                raise _Bad(f"expected {'integers' if integer else 'real numbers'}; found {v!r}")
        a, b = value
        if a < lo or b < a:
            raise _Bad(f"expected {lo:g} <= lo <= hi; found [{a:g}, {b:g}]")
        return (int(a), int(b)) if integer else (float(a), float(b))
    return parse


def _scalar_or_vector(value: Any) -> float | np.ndarray:
    """A non-negative number, or a non-empty list of them (one per state)."""
    if _is_number(value):
        v = float(value)
        if not math.isfinite(v) or v < 0:
            raise _Bad(f"expected a non-negative number or one per state; found {v:g}")
        return v
    arr = _vector(value)
    if np.any(arr < 0):
        raise _Bad(f"expected non-negative entries; entry {int(np.argmax(arr < 0)) + 1} is {arr[arr < 0][0]:g}")
    return arr


def _indices(value: Any) -> tuple:
    """A non-empty list of distinct state indices (0-based)."""
    if not isinstance(value, list) or not value:
        raise _Bad(f"expected a non-empty list of state indices; found {_typename(value)}")
    for v in value:
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise _Bad(f"expected integers >= 0 (0-based state indices); found {v!r}")
    if len(set(value)) != len(value):
        raise _Bad(f"expected distinct indices; found {value}")
    return tuple(int(v) for v in value)


def _text(value: Any) -> str:
    if not isinstance(value, str):
        raise _Bad(f"expected a string; found {_typename(value)}")
    return value


def _typename(v: Any) -> str:
    return {bool: "a boolean", int: "an integer", float: "a float", str: "a string", list: "a list",
            dict: "a table"}.get(type(v), type(v).__name__)


def _time_basis(value: Any) -> str:
    spec = _text(value)
    if spec == "":
        return spec
    from rrtqx.errors import ParameterError
    from rrtqx.learning.basis import parse_time_basis

    try:
        parse_time_basis(spec, 1.0)
    except ParameterError:
        raise _Bad(f"expected 'constant', 'legendre:K' or 'hat:N' (K, N >= 1); found {spec!r}") from None
    return spec


_POSITIVE = _real(0.0, lo_open=True, what="a positive number")
_NONNEG = _real(0.0, what="a non-negative number")

_REQUIRED = object()

#: The schema: table -> key -> (parser, default). ``_REQUIRED`` marks a required key.
_SCHEMA: dict[str, dict[str, tuple[Callable[[Any], Any], Any]]] = {
    "system": {"A": (_matrix, _REQUIRED), "B": (_matrix, _REQUIRED), "F": (_matrix, _REQUIRED)},
    "cost": {
        "M": (_matrix, _REQUIRED),
        "R": (_matrix, _REQUIRED),
        "gamma": (_real(what="a positive number"), _REQUIRED),
        "P_T": (_matrix, _REQUIRED),
        "horizon": (_real(what="a positive number"), _REQUIRED),
    },
    "game": {"x0": (_vector, _REQUIRED), "x_r": (_vector, _REQUIRED), "dt": (_POSITIVE, 1e-3)},
    "disturbance": {
        "kind": (_choice("zero", "sine", "uniform", "bandlimited", "bangbang", "replay"), "zero"),
        "amplitude": (_NONNEG, 0.0),
        "bound": (_NONNEG, None),
        "frequency": (_NONNEG, 1.0),
        "phase": (_real(), 0.0),
        "hold": (_POSITIVE, 0.1),
        "bandwidth": (_POSITIVE, 2.0),
        "file": (_text, ""),
    },
    "sensing": {
        "noise_std": (_scalar_or_vector, 0.0),
        "noise_bandwidth": (_POSITIVE, None),
    },
    "actuation": {
        "u_max": (_POSITIVE, None),
        "delay_steps": (_integer(0), 0),
    },
    "plant": {
        "drag": (_NONNEG, 0.0),
        "drag_states": (_indices, None),
    },
    "learning": {
        "alpha_c": (_POSITIVE, _REQUIRED),
        "alpha_a": (_POSITIVE, _REQUIRED),
        "alpha_d": (_POSITIVE, _REQUIRED),
        "bellman_window": (_POSITIVE, 0.01),
        "learner": (_choice("paper", "consistent"), "paper"),
        "time_basis": (_time_basis, ""),
        "probe_scale": (_NONNEG, 0.01),
    },
    "trigger": {
        "beta": (_real(0.0, 1.0, hi_open=True, what="a number"), _REQUIRED),
        "L": (_POSITIVE, _REQUIRED),
        "L1": (_POSITIVE, _REQUIRED),
        "upper_bar": (_real(0.0, 1.0, lo_open=True, what="a fraction"), 0.95),
        "dwell": (_NONNEG, None),
    },
    "navigation": {
        "start": (_vector, _REQUIRED),
        "goal": (_vector, _REQUIRED),
        "rho": (_real(0.0, 1.0, lo_open=True, hi_open=True, what="a number"), _REQUIRED),
        "perception_radius": (_POSITIVE, _REQUIRED),
        "dt": (_POSITIVE, 0.01),
        "max_time": (_POSITIVE, 600.0),
        "init_scale": (_NONNEG, 0.1),
        "keep_weights": (_boolean, False),
        "dynamics": (_choice("error", "absolute"), "error"),
        "perception_period": (_POSITIVE, 0.1),
        "robot_radius": (_NONNEG, 0.0),
    },
    "world": {
        "bounds": (_matrix, [[-50.0, 50.0], [-50.0, 50.0]]),
        "trees": (_integer(0), 40),
        "tree_radius": (_range(lo=0.1), (1.5, 3.5)),
        "tree_vertices": (_range(integer=True, lo=3), (5, 8)),
        "min_gap": (_NONNEG, 3.0),
        "clear_radius": (_NONNEG, 6.0),
        "endpoint_jitter": (_NONNEG, 5.0),
        "dynamic": (_choice("static", "vanish", "move"), "static"),
        "dynamic_fraction": (_real(0.0, 1.0, what="a fraction"), 0.3),
        "mean_present": (_POSITIVE, 15.0),
        "mean_absent": (_POSITIVE, 10.0),
        "move_distance": (_NONNEG, 8.0),
        "kind": (_choice("forest", "city"), "forest"),
        "blocks": (_integer(1), 5),
        "street_width": (_POSITIVE, 8.0),
        "building_height": (_range(lo=0.1), (8.0, 35.0)),
        "footprint_fill": (_range(lo=0.01), (0.6, 1.0)),
    },
    "planner": {
        "delta": (_POSITIVE, 5.0),
        "epsilon": (_NONNEG, 0.5),
        "initial_nodes": (_integer(2), 2500),
        "samples_per_second": (_NONNEG, 20.0),
        "p_kin": (_integer(3), 8),
        "augmentation_step": (_POSITIVE, 0.25),
        "augmentation_margin": (_NONNEG, 0.0),
        "augmentation": (_boolean, True),
    },
}
_TOP_LEVEL = {"name": _text, "description": _text, "reference": _text}
_REQUIRED_TABLES = ("system", "cost")


# --------------------------------------------------------------------------------------
# dataclasses
# --------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class GameSpec:
    """One boundary-value problem: drive ``x0`` to ``x_r`` over the horizon (Section VI-A)."""

    x0: np.ndarray
    x_r: np.ndarray
    dt: float = 1e-3


@dataclass(frozen=True, eq=False)
class DisturbanceSpec:
    """The disturbance ``d(t)`` applied by the simulated world (and measured by the robot).

    ``bound`` is the admissible set ``|d_i| <= bound`` (None: the amplitude, see :attr:`admissible`);
    ``replay`` is the signal read from ``file`` (kind ``"replay"``).
    """

    kind: str = "zero"
    amplitude: float = 0.0
    frequency: float = 1.0
    phase: float = 0.0
    hold: float = 0.1
    bound: float | None = None
    bandwidth: float = 2.0
    file: str = ""
    replay: Any = None

    @property
    def admissible(self) -> float:
        """The bound of the admissible set: ``bound``, or the amplitude (the replayed peak) without one."""
        if self.bound is not None:
            return self.bound
        return self.replay.peak if self.replay is not None else self.amplitude


@dataclass(frozen=True, eq=False)
class SensingSpec:
    """What the robot measures of its state (:mod:`rrtqx.sim.sensing`): ``x + v``.

    ``noise_std`` is v's standard deviation, one number or one per state, in the state's units;
    v is white unless ``noise_bandwidth`` (Hz) is given (then first-order low-pass coloured, same std).
    """

    noise_std: Any = 0.0
    noise_bandwidth: float | None = None

    @property
    def exact(self) -> bool:
        """No measurement noise."""
        return not np.any(np.asarray(self.noise_std, float) > 0)


@dataclass(frozen=True)
class ActuationSpec:
    """What the actuators do with a commanded input (:mod:`rrtqx.sim.sensing`).

    ``u_max``: each input is clipped to ``|u_i| <= u_max`` (None: no limit); ``delay_steps``: the
    input applied at sample k is the one commanded at sample ``k - delay_steps`` (zero before).
    """

    u_max: float | None = None
    delay_steps: int = 0

    @property
    def exact(self) -> bool:
        """The commanded input is applied as it is, at once."""
        return self.u_max is None and self.delay_steps == 0


@dataclass(frozen=True)
class PlantSpec:
    """The simulated plant beyond (1): quadratic drag ``-drag |v_i| v_i`` on the states ``drag_states``."""

    drag: float = 0.0
    drag_states: tuple = ()

    @property
    def linear(self) -> bool:
        """The plant is (1) itself."""
        return self.drag == 0.0


@dataclass(frozen=True)
class LearningSpec:
    """Learning rates of (35), (36), (37) and the Bellman window Delta t of (26)."""

    alpha_c: float
    alpha_a: float
    alpha_d: float
    bellman_window: float = 0.01
    learner: str = "paper"
    time_basis: str = ""
    probe_scale: float = 0.01


@dataclass(frozen=True)
class TriggerSpec:
    """Event-trigger constants of (41): beta, L, L1, the upper bar (Section VI-A: 95 %) and the dwell."""

    beta: float
    L: float
    L1: float
    upper_bar: float = 0.95
    dwell: float | None = None


@dataclass(frozen=True, eq=False)
class NavigationSpec:
    """Navigation task of Section VI-B: start and goal states, rho, perception radius.

    The remaining fields configure the simulation of Algorithm 1 (see the module docstring
    and :mod:`rrtqx.navigation`).
    """

    start: np.ndarray
    goal: np.ndarray
    rho: float
    perception_radius: float
    dt: float = 0.01
    max_time: float = 600.0
    init_scale: float = 0.1
    keep_weights: bool = False
    dynamics: str = "error"
    perception_period: float = 0.1
    robot_radius: float = 0.0


@dataclass(frozen=True, eq=False)
class WorldSpec:
    """The random forest (:mod:`rrtqx.sim.world`); defaults when ``[world]`` is absent."""

    bounds: np.ndarray = field(default_factory=lambda: np.array([[-50.0, 50.0], [-50.0, 50.0]]))
    trees: int = 40
    tree_radius: tuple = (1.5, 3.5)
    tree_vertices: tuple = (5, 8)
    min_gap: float = 3.0
    clear_radius: float = 6.0
    endpoint_jitter: float = 5.0
    dynamic: str = "static"
    dynamic_fraction: float = 0.3
    mean_present: float = 15.0
    mean_absent: float = 10.0
    move_distance: float = 8.0
    kind: str = "forest"
    blocks: int = 5
    street_width: float = 8.0
    building_height: tuple = (8.0, 35.0)
    footprint_fill: tuple = (0.6, 1.0)


@dataclass(frozen=True)
class PlannerSpec:
    """RRT^X and augmentation (8) settings (:mod:`rrtqx.navigation`); defaults when absent."""

    delta: float = 5.0
    epsilon: float = 0.5
    initial_nodes: int = 2500
    samples_per_second: float = 20.0
    p_kin: int = 8
    augmentation_step: float = 0.25
    augmentation_margin: float = 0.0
    augmentation: bool = True


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated scenario.

    Attributes
    ----------
    name : str
        Preset name or file stem.
    problem : GameProblem
        The game (1), (3).
    game, learning, trigger, navigation : optional specs
        ``None`` when the table is absent.
    world, planner : WorldSpec, PlannerSpec
        Defaults when the table is absent.
    disturbance : DisturbanceSpec
        Zero when the table is absent.
    sensing, actuation, plant : SensingSpec, ActuationSpec, PlantSpec
        Exact measurements, ideal actuators and the linear plant (1) when the table is absent.
    source : str
        ``"preset:NAME"`` or the file path.
    """

    name: str
    problem: GameProblem
    disturbance: DisturbanceSpec = field(default_factory=DisturbanceSpec)
    sensing: SensingSpec = field(default_factory=SensingSpec)
    actuation: ActuationSpec = field(default_factory=ActuationSpec)
    plant: PlantSpec = field(default_factory=PlantSpec)
    game: GameSpec | None = None
    learning: LearningSpec | None = None
    trigger: TriggerSpec | None = None
    navigation: NavigationSpec | None = None
    world: WorldSpec = field(default_factory=WorldSpec)
    planner: PlannerSpec = field(default_factory=PlannerSpec)
    description: str = ""
    reference: str = ""
    source: str = ""


# --------------------------------------------------------------------------------------
# loading
# --------------------------------------------------------------------------------------


def list_presets() -> list[str]:
    """Names of the scenarios shipped inside the package."""
    root = resources.files(_PRESET_PACKAGE)
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".toml"))


def load_scenario(spec: str | Path) -> Scenario:
    """Load a scenario from a preset name or a TOML file path.

    Parameters
    ----------
    spec : str or pathlib.Path
        A preset name (see :func:`list_presets`) or a path to a ``.toml`` file.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        Missing file, TOML syntax error, unknown or missing key, or an invalid value; the
        message names the file and the key.
    """
    text_spec = str(spec)
    if text_spec in list_presets():
        data = resources.files(_PRESET_PACKAGE).joinpath(f"{text_spec}.toml").read_bytes()
        return _parse_bytes(data, origin=f"preset {text_spec}", name=text_spec, source=f"preset:{text_spec}")
    path = Path(text_spec)
    if not path.exists():
        raise ScenarioError(
            f"scenario {text_spec!r}: no such file, and not a preset (presets: {', '.join(list_presets())})"
        )
    if not path.is_file():
        raise ScenarioError(f"scenario {text_spec!r}: not a regular file")
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise ScenarioError(f"scenario {text_spec!r}: cannot read ({exc.strerror})") from None
    return _parse_bytes(data, origin=str(path), name=path.stem, source=str(path))


def _parse_bytes(data: bytes, origin: str, name: str, source: str) -> Scenario:
    try:
        raw = tomllib.loads(data.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"{origin}: not UTF-8 text ({exc.reason} at byte {exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{origin}: TOML syntax error: {exc}") from None
    return parse_scenario(raw, origin=origin, name=name, source=source)


def _disturbance(d: dict, q: int, source: str, fail) -> DisturbanceSpec:
    """The ``[disturbance]`` table: the family inside its bound, and the replayed signal read."""
    if d["bound"] is not None and d["kind"] not in ("zero", "replay") and d["amplitude"] > d["bound"]:
        raise fail("disturbance.amplitude", f"expected an amplitude within the bound {d['bound']:g}; "
                                            f"found {d['amplitude']:g}")
    if d["kind"] != "replay":
        if d["file"]:
            raise fail("disturbance.file", f"a recorded signal goes with kind = \"replay\"; found kind = \"{d['kind']}\"")
        return DisturbanceSpec(**d)
    if not d["file"]:
        raise fail("disturbance.file", "missing required key (kind = \"replay\" replays a recorded signal)")
    from rrtqx.sim.replay import load_replay

    path = Path(d["file"])
    if not path.is_absolute() and source:
        path = Path(source).parent / path
    try:
        sig = load_replay(path, q=q, bound=d["bound"], where="disturbance.file")
    except ScenarioError as exc:
        raise fail("disturbance.file", str(exc).removeprefix("disturbance.file: ")) from None
    return DisturbanceSpec(**d, replay=sig)


def _imperfections(parsed: dict, n: int, fail) -> tuple[SensingSpec, ActuationSpec, PlantSpec]:
    """The ``[sensing]``, ``[actuation]`` and ``[plant]`` tables, checked against the state's size n."""
    se = parsed.get("sensing", {"noise_std": 0.0, "noise_bandwidth": None})
    std = se["noise_std"]
    if isinstance(std, np.ndarray):
        if std.shape != (n,):
            raise fail("sensing.noise_std", f"expected one number or {n} (one per state); found {std.shape[0]}")
        std.setflags(write=False)
    sensing = SensingSpec(noise_std=std, noise_bandwidth=se["noise_bandwidth"])
    actuation = ActuationSpec(**parsed["actuation"]) if "actuation" in parsed else ActuationSpec()
    pl = parsed.get("plant", {"drag": 0.0, "drag_states": None})
    states = pl["drag_states"]
    if states is None:
        if pl["drag"] > 0 and n % 2:
            raise fail("plant.drag_states", f"missing required key (n = {n} is odd: say which states are velocities)")
        states = tuple(range(n // 2, n)) if pl["drag"] > 0 else ()
    elif max(states) >= n:
        raise fail("plant.drag_states", f"expected indices below n = {n}; found {max(states)}")
    return sensing, actuation, PlantSpec(drag=pl["drag"], drag_states=states)


def parse_scenario(raw: Mapping[str, Any], origin: str = "scenario", name: str = "scenario",
                   source: str = "") -> Scenario:
    """Validate a parsed TOML document (a mapping) into a :class:`Scenario`.

    Parameters
    ----------
    raw : mapping
        The document, as returned by :func:`tomllib.loads`.
    origin : str
        Prefix of error messages (file or preset).
    name, source : str
        Recorded in the result.

    Raises
    ------
    ScenarioError
        See :func:`load_scenario`.
    """
    def fail(key: str, msg: str) -> ScenarioError:
        return ScenarioError(f"{origin}: scenario.{key}: {msg}")

    tables: dict[str, dict[str, Any]] = {}
    top: dict[str, Any] = {}
    for key, value in raw.items():
        if key in _SCHEMA:
            if not isinstance(value, dict):
                raise fail(key, f"expected a table [{key}]; found {_typename(value)}")
            tables[key] = value
        elif key in _TOP_LEVEL:
            try:
                top[key] = _TOP_LEVEL[key](value)
            except _Bad as exc:
                raise fail(key, str(exc)) from None
        else:
            known = sorted(set(_SCHEMA) | set(_TOP_LEVEL))
            raise fail(key, f"unknown key; expected one of {', '.join(known)}")
    for t in _REQUIRED_TABLES:
        if t not in tables:
            raise fail(t, f"missing required table [{t}]")

    parsed: dict[str, dict[str, Any]] = {}
    for tname, table in tables.items():
        schema = _SCHEMA[tname]
        out: dict[str, Any] = {}
        for key, value in table.items():
            if key not in schema:
                raise fail(f"{tname}.{key}", f"unknown key; expected one of {', '.join(schema)}")
            try:
                out[key] = schema[key][0](value)
            except _Bad as exc:
                raise fail(f"{tname}.{key}", str(exc)) from None
        for key, (_, default) in schema.items():
            if key not in out:
                if default is _REQUIRED:
                    raise fail(f"{tname}.{key}", "missing required key")
                out[key] = default
        parsed[tname] = out

    sysd, cost = parsed["system"], parsed["cost"]
    try:
        problem = GameProblem(A=sysd["A"], B=sysd["B"], F=sysd["F"], M=cost["M"], R=cost["R"],
                              gamma=cost["gamma"], P_T=cost["P_T"], T=cost["horizon"])
    except RrtqxError as exc:
        msg = str(exc)
        if msg.startswith("Incompatible dimensions of "):
            key, rest = msg[len("Incompatible dimensions of "):].split(";", 1)
            raise fail(key, f"incompatible dimensions;{rest}") from None
        key, _, rest = msg.partition(": ")
        raise fail(key, rest) from None

    n = problem.n

    def state_vector(tname: str, key: str) -> np.ndarray:
        v = parsed[tname][key]
        if v.shape != (n,):
            raise fail(f"{tname}.{key}", f"expected a state of length {n}; found length {v.shape[0]}")
        v.setflags(write=False)
        return v

    game = None
    if "game" in parsed:
        g = parsed["game"]
        game = GameSpec(x0=state_vector("game", "x0"), x_r=state_vector("game", "x_r"), dt=g["dt"])
        if g["dt"] > problem.T:
            raise fail("game.dt", f"expected a step no longer than the horizon {problem.T:g}; found {g['dt']:g}")
    navigation = None
    if "navigation" in parsed:
        nv = parsed["navigation"]
        rest = {k: v for k, v in nv.items() if k not in ("start", "goal")}
        navigation = NavigationSpec(start=state_vector("navigation", "start"),
                                    goal=state_vector("navigation", "goal"), **rest)
        if n < 2:
            raise fail("navigation", f"expected a state with planar positions (n >= 2); found n = {n}")
        pd = len(np.asarray(parsed.get("world", {}).get("bounds", [[0, 1], [0, 1]])))
        if n < pd:
            raise fail("navigation", f"expected a state with {pd} position components (n >= {pd}); found n = {n}")
        if nv["dt"] > problem.T:
            raise fail("navigation.dt", f"expected a step no longer than the horizon {problem.T:g}; found {nv['dt']:g}")
    world = WorldSpec()
    if "world" in parsed:
        w = dict(parsed["world"])
        b = np.asarray(w["bounds"], float)
        if w["kind"] == "city":
            if b.shape != (3, 2) or not np.all(b[:, 1] > b[:, 0]):
                raise fail("world.bounds", f"expected [[xmin, xmax], [ymin, ymax], [zmin, zmax]] with min < max "
                                           f"for a city; found {b.tolist()}")
            if w["footprint_fill"][1] > 1.0:
                raise fail("world.footprint_fill", f"expected fractions <= 1; found {list(w['footprint_fill'])}")
        elif b.shape != (2, 2) or not np.all(b[:, 1] > b[:, 0]):
            raise fail("world.bounds", f"expected [[xmin, xmax], [ymin, ymax]] with min < max; found {b.tolist()}")
        w["bounds"] = b
        world = WorldSpec(**w)
    planner = PlannerSpec(**parsed["planner"]) if "planner" in parsed else PlannerSpec()
    disturbance = _disturbance(parsed["disturbance"], problem.q, source, fail) if "disturbance" in parsed \
        else DisturbanceSpec()
    sensing, actuation, plant = _imperfections(parsed, n, fail)
    learning = LearningSpec(**parsed["learning"]) if "learning" in parsed else None
    trigger = TriggerSpec(**parsed["trigger"]) if "trigger" in parsed else None
    if learning is not None and learning.bellman_window > problem.T:
        raise fail("learning.bellman_window",
                   f"expected a window shorter than the horizon {problem.T:g}; found {learning.bellman_window:g}")
    return Scenario(name=top.get("name", name), problem=problem, disturbance=disturbance, sensing=sensing,
                    actuation=actuation, plant=plant, game=game,
                    learning=learning, trigger=trigger, navigation=navigation, world=world,
                    planner=planner, description=top.get("description", ""), reference=top.get("reference", ""),
                    source=source)
