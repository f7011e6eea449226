"""WORLD and EVENTS files of ``rrtqx plan``: parsing and validation.

WORLD, in the plane::

    {"bounds": [[xmin, xmax], [ymin, ymax]],
     "obstacles": [{"id": "o1", "circle": {"center": [x, y], "radius": r}},
                   {"id": "o2", "polygon": [[x, y], ...]}]}

and in space (three rows of bounds)::

    {"bounds": [[xmin, xmax], [ymin, ymax], [zmin, zmax]],
     "obstacles": [{"id": "s1", "sphere": {"center": [x, y, z], "radius": r}},
                   {"id": "b1", "box": {"min": [x, y, z], "max": [x, y, z]}},
                   {"id": "p1", "polytope": [[x, y, z], ...]}]}

EVENTS (applied while the tree grows)::

    [{"after_samples": k, "add": OBSTACLE}, {"after_samples": k, "remove": "ID"}]

Every problem raises :class:`rrtqx.errors.ScenarioError` with one line naming the file and
the field.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from rrtqx.errors import RrtqxError, ScenarioError
from rrtqx.planning.geometry import Box, Circle, ConvexPolygon, ConvexPolytope, Sphere

_KINDS = {2: ("circle", "polygon"), 3: ("sphere", "box", "polytope")}
from rrtqx.planning.rrtx import bounds_scale_problem

__all__ = ["World", "Event", "load_world", "load_events", "parse_world", "parse_events",
           "parse_obstacle", "check_endpoint"]


@dataclass
class World:
    """A bounded workspace with obstacles.

    Attributes
    ----------
    bounds : ndarray, shape (2, 2)
    obstacles : list of Circle or ConvexPolygon
    source : str
        File name used in messages.
    """

    bounds: np.ndarray
    obstacles: list = field(default_factory=list)
    source: str = "<world>"


@dataclass
class Event:
    """One obstacle change: ``add`` an obstacle or ``remove`` an id after ``after_samples``."""

    after_samples: int
    add: object | None = None
    remove: str | None = None
    index: int = -1  #: position in the EVENTS file (for messages)


def _read_json(path) -> tuple[object, str]:
    name = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(f"{name}: file not found") from None
    except IsADirectoryError:
        raise ScenarioError(f"{name}: is a directory, expected a JSON file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{name}: cannot read ({exc})") from None
    try:
        return json.loads(text), name
    except json.JSONDecodeError as exc:
        raise ScenarioError(f"{name}: malformed JSON at line {exc.lineno} column {exc.colno}: {exc.msg}") from None


def _number(x, where: str) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(float(x)):
        raise ScenarioError(f"{where}: expected a finite number; found {json.dumps(x)}")
    return float(x)


_COORDS = {2: "[x, y]", 3: "[x, y, z]"}


def _point(x, where: str, dim: int = 2) -> list[float]:
    if not isinstance(x, list) or len(x) != dim:
        raise ScenarioError(f"{where}: expected a point {_COORDS[dim]}; found {json.dumps(x)}")
    return [_number(x[k], f"{where}[{k}]") for k in range(dim)]


def _ball(obj, where: str, oid: str, kind: str, cls, dim: int):
    c = obj[kind]
    if not isinstance(c, dict) or set(c) != {"center", "radius"}:
        raise ScenarioError(f"{where}.{kind}: expected {{\"center\": {_COORDS[dim]}, \"radius\": r}}; "
                            f"found {json.dumps(c)}")
    center = _point(c["center"], f"{where}.{kind}.center", dim)
    r = _number(c["radius"], f"{where}.{kind}.radius")
    if r < 0:
        raise ScenarioError(f"{where}.{kind}.radius: expected a radius >= 0; found {r}")
    return cls(oid, center, r)


def _vertices(obj, where: str, oid: str, kind: str, cls, dim: int, least: int):
    v = obj[kind]
    if not isinstance(v, list):
        raise ScenarioError(f"{where}.{kind}: expected a list of vertices [{_COORDS[dim]}, ...]; found {json.dumps(v)}")
    if len(v) < least:
        raise ScenarioError(f"{where}.{kind}: expected at least {least} vertices; found {len(v)}")
    pts = [_point(p, f"{where}.{kind}[{i}]", dim) for i, p in enumerate(v)]
    try:
        return cls(oid, pts)
    except RrtqxError as exc:
        raise ScenarioError(f"{where}.{kind}: {exc}") from None


def _box(obj, where: str, oid: str):
    b = obj["box"]
    if not isinstance(b, dict) or set(b) != {"min", "max"}:
        raise ScenarioError(f"{where}.box: expected {{\"min\": [x, y, z], \"max\": [x, y, z]}}; found {json.dumps(b)}")
    lo, hi = _point(b["min"], f"{where}.box.min", 3), _point(b["max"], f"{where}.box.max", 3)
    if not all(h > lo_ for lo_, h in zip(lo, hi)):
        raise ScenarioError(f"{where}.box: expected min < max on every axis; found min {lo}, max {hi}")
    return Box(oid, lo, hi)


def parse_obstacle(obj, where: str, dim: int = 2):
    """Build an obstacle from its JSON object.

    Parameters
    ----------
    obj : dict
        In the plane ``{"id": ..., "circle": {"center", "radius"}}`` or ``{"id": ..., "polygon": [...]}``;
        in space ``{"id": ..., "sphere": {"center", "radius"}}``, ``{"id": ..., "box": {"min", "max"}}`` or
        ``{"id": ..., "polytope": [[x, y, z], ...]}`` (a convex polytope by its vertices).
    where : str
        Location used in error messages (file and field).
    dim : int
        2 or 3: the world's dimension.

    Returns
    -------
    Circle, ConvexPolygon, Sphere, Box or ConvexPolytope

    Raises
    ------
    ScenarioError
        Missing or non-string id, unknown kind or one of the other dimension, bad shape.
    """
    if not isinstance(obj, dict):
        raise ScenarioError(f"{where}: expected an object; found {json.dumps(obj)}")
    oid = obj.get("id")
    if not isinstance(oid, str) or not oid:
        raise ScenarioError(f"{where}.id: expected a non-empty string; found {json.dumps(oid)}")
    kinds = [k for k in obj if k != "id"]
    allowed = _KINDS[dim]
    if len(kinds) == 1 and kinds[0] in _KINDS[5 - dim]:
        raise ScenarioError(f"{where} (id {oid!r}): a {kinds[0]} in a {dim}-D world; expected one of "
                            f"{', '.join(repr(k) for k in allowed)}")
    if kinds == ["circle"]:
        return _ball(obj, where, oid, "circle", Circle, 2)
    if kinds == ["polygon"]:
        return _vertices(obj, where, oid, "polygon", ConvexPolygon, 2, 3)
    if kinds == ["sphere"]:
        return _ball(obj, where, oid, "sphere", Sphere, 3)
    if kinds == ["polytope"]:
        return _vertices(obj, where, oid, "polytope", ConvexPolytope, 3, 4)
    if kinds == ["box"]:
        try:
            return _box(obj, where, oid)
        except RrtqxError as exc:
            if isinstance(exc, ScenarioError):
                raise
            raise ScenarioError(f"{where}.box: {exc}") from None
    raise ScenarioError(f"{where} (id {oid!r}): unknown obstacle kind {kinds!r}; expected exactly one of "
                        f"{', '.join(repr(k) for k in allowed)}")


def parse_world(obj, name: str = "<world>") -> World:
    """Validate a WORLD object; see the module docstring.

    Raises
    ------
    ScenarioError
    """
    if not isinstance(obj, dict):
        raise ScenarioError(f"{name}: expected a JSON object with 'bounds' and 'obstacles'")
    extra = set(obj) - {"bounds", "obstacles"}
    if extra:
        raise ScenarioError(f"{name}: unknown key(s) {sorted(extra)}; expected 'bounds', 'obstacles'")
    if "bounds" not in obj:
        raise ScenarioError(f"{name}.bounds: missing")
    b = obj["bounds"]
    if not isinstance(b, list) or len(b) not in (2, 3):
        raise ScenarioError(f"{name}.bounds: expected [[xmin, xmax], [ymin, ymax]] (and [zmin, zmax] in space); "
                            f"found {json.dumps(b)}")
    bounds = np.array([_point(row, f"{name}.bounds[{k}]") for k, row in enumerate(b)])
    if not np.all(bounds[:, 1] > bounds[:, 0]):
        raise ScenarioError(f"{name}.bounds: expected min < max on every axis; found {bounds.tolist()}")
    problem = bounds_scale_problem(bounds)
    if problem:
        raise ScenarioError(f"{name}.bounds: {problem}")
    obs_list = obj.get("obstacles", [])
    if not isinstance(obs_list, list):
        raise ScenarioError(f"{name}.obstacles: expected a list; found {json.dumps(obs_list)}")
    obstacles, seen = [], set()
    for i, o in enumerate(obs_list):
        ob = parse_obstacle(o, f"{name}.obstacles[{i}]", len(bounds))
        if ob.id in seen:
            raise ScenarioError(f"{name}.obstacles[{i}].id: duplicate id {ob.id!r}")
        seen.add(ob.id)
        obstacles.append(ob)
    return World(bounds, obstacles, name)


def load_world(path) -> World:
    """Read and validate a WORLD file.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    World

    Raises
    ------
    ScenarioError
        Missing file, malformed JSON, or any invalid field.
    """
    obj, name = _read_json(path)
    return parse_world(obj, name)


def parse_events(obj, world: World, name: str = "<events>") -> list[Event]:
    """Validate an EVENTS list against ``world``; return events sorted by ``after_samples``.

    Ids are tracked in order (stable sort by ``after_samples``): removing an id that does not
    exist at that point, or adding an id that does, is an error.

    Raises
    ------
    ScenarioError
    """
    if not isinstance(obj, list):
        raise ScenarioError(f"{name}: expected a JSON list of events")
    events = []
    for i, e in enumerate(obj):
        where = f"{name}[{i}]"
        if not isinstance(e, dict):
            raise ScenarioError(f"{where}: expected an object; found {json.dumps(e)}")
        k = e.get("after_samples")
        if isinstance(k, bool) or not isinstance(k, int) or k < 0:
            raise ScenarioError(f"{where}.after_samples: expected an integer >= 0; found {json.dumps(k)}")
        acts = [a for a in e if a != "after_samples"]
        if acts == ["add"]:
            events.append((k, i, Event(k, add=parse_obstacle(e["add"], f"{where}.add", len(world.bounds)), index=i)))
        elif acts == ["remove"]:
            rid = e["remove"]
            if not isinstance(rid, str):
                raise ScenarioError(f"{where}.remove: expected an obstacle id string; found {json.dumps(rid)}")
            events.append((k, i, Event(k, remove=rid, index=i)))
        else:
            raise ScenarioError(f"{where}: expected exactly one of 'add', 'remove' besides 'after_samples'; found {acts}")
    events.sort(key=lambda t: (t[0], t[1]))
    ids = {o.id for o in world.obstacles}
    for k, i, ev in events:
        if ev.add is not None:
            if ev.add.id in ids:
                raise ScenarioError(f"{name}[{i}].add.id: obstacle id {ev.add.id!r} already exists")
            ids.add(ev.add.id)
        else:
            if ev.remove not in ids:
                raise ScenarioError(f"{name}[{i}].remove: unknown obstacle id {ev.remove!r}")
            ids.discard(ev.remove)
    return [ev for _, _, ev in events]


def load_events(path, world: World) -> list[Event]:
    """Read and validate an EVENTS file; see :func:`parse_events`."""
    obj, name = _read_json(path)
    return parse_events(obj, world, name)


def check_endpoint(world: World, xy, what: str) -> None:
    """Raise ScenarioError if ``xy`` is outside the bounds or inside an obstacle of ``world``.

    Parameters
    ----------
    world : World
    xy : sequence of d floats (the world's dimension)
    what : str
        Name used in the message (``--start`` or ``--goal``).
    """
    b = world.bounds
    d = len(b)
    if len(xy) != d:
        raise ScenarioError(f"{what}: expected {d} coordinates {_COORDS[d]} for the {d}-D world {world.source}; "
                            f"found {len(xy)}")
    p = np.array([float(c) for c in xy])
    shown = "(" + ", ".join(str(float(c)) for c in p) + ")"
    if not np.all(np.isfinite(p)):
        raise ScenarioError(f"{what}: expected finite coordinates; found {shown}")
    if not np.all((b[:, 0] <= p) & (p <= b[:, 1])):
        raise ScenarioError(f"{what} {shown} is outside the bounds {b.tolist()} of {world.source}")
    for o in world.obstacles:
        if o.contains(p)[0]:
            raise ScenarioError(f"{what} {shown} lies inside obstacle {o.id!r} of {world.source}")
