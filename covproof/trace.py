"""The frozen record of one run: samples, positions and events.

Between two consecutive samples every robot moves along a straight segment at
constant speed, so the trace is an exact record of the model (DESIGN.md, motion
semantics). The JSON form is ``covproof.trace/1``, documented in
``docs/trace-schema.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from covproof.errors import InputError, short_repr
from covproof.geo import frame_from_json
from covproof.io import read_json_arrays, write_json_atomic
from covproof.layout import Layout, layout_from_geojson
from covproof.params import Params, params_from_mapping

SCHEMA = "covproof.trace/1"

#: Algorithms a trace can record: ``"paper"`` (the 2007 zigzag formation, the
#: model in :mod:`covproof.model`) and ``"rekleitis2004"`` (the complete-coverage
#: baseline of the paper's §3, :mod:`covproof.baseline`). A trace without the
#: field was written before the baseline existed and reads as ``"paper"``.
ALGORITHMS: tuple[str, ...] = ("paper", "rekleitis2004")

#: Event kinds and what their ``robots`` and extra fields mean. Robots are
#: 0-based indices into ``positions[k]`` (robot i is the paper's robot i+1).
EVENT_KINDS: dict[str, str] = {
    "start": "the run begins; robots = all; strip = 0",
    "obstacle_detected": "robots = [detector]; obstacle = index; distance, bearing",
    "split": "a (sub)group splits; robots = [j, j+1], the split pair (the only chain link allowed to break); group = [a, b]; obstacle; depth",
    "split_refused": "a subgroup meets a new obstacle but is too small to split; robots = [a, b] (its ends); size",
    "made_leader": "an end robot of a subgroup becomes a leader for a nested split (§2.3); robots = [i]; obstacle",
    "leader_released": "a made leader returns to follower (§2.3); robots = [i]; follows = neighbour index; reason = 'alone' when it gave up waiting with none of its subgroup in sight",
    "wall_follow_on": "robots = [i]; obstacle; reason = 'unreachable' | 'blocked' | 'no-neighbour' | 'leader' | 'approach'",
    "wall_follow_off": "robots = [i]; obstacle",
    "stretch": "formation angle of a subgroup changed (§2.4); robots = [a, b]; angle (rad)",
    "dead_end": "a leader detects a dead end (§2.5); robots = [leader]; obstacle",
    "boundary_projection": "a leader projects its boundary outwards (§2.5); robots = [leader]; offset (m, total); count",
    "boundary_restored": "a leader returns to its strip boundary; robots = [leader]",
    "leader_speed_capped": "a leader would need more than v_max to keep its y-speed (§2.5); robots = [leader]; needed",
    "rejoin": "the split pair met in their desired relative position, 'passed' signal sent; robots = [j, j+1]; group = [a, b]",
    "strip_end": "the formation reached the end of a strip; strip",
    "transition_start": "moving to the next strip (§2.6); strip = the next one",
    "transition_end": "the next strip starts; strip; heading (+1 or -1)",
    "finish": "the last strip is done; the run ends normally",
    "cell_closed": "baseline only: a platoon's cell closed against an obstacle; robots = its members, who join the platoon on the obstacle's other side; obstacle; height (m, strip frame)",
    "cup_swept": "baseline only: a boundary leader swept the cup behind a boundary obstacle while its platoon waited; robots = [leader]; obstacle; side; until (s, when it is back)",
    "time_limit": "the simulated-time limit was reached: something is stuck; limit (s)",
    "mode": "a robot's role or mode changed (covproof.model.modes); robots = [i]; role; mode; subgroup = [a, b]; condition, side, obstacle when wall-following",
    "stuck": "the group made no progress for a while (engine's stall window, 20 d / v and at least 60 s) or a leader exceeded the projection limit; the run ends; robots; reason",
}


@dataclass(frozen=True, slots=True)
class Event:
    """A discrete event: time, kind, robots involved and kind-specific data."""

    t: float
    kind: str
    robots: tuple[int, ...] = ()
    data: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"t": self.t, "kind": self.kind, "robots": list(self.robots)}
        out.update(self.data)
        return out


@dataclass(frozen=True, slots=True)
class Strip:
    """A scanning strip: x range in layout coordinates and sweep heading (+1 = +y)."""

    index: int
    x_min: float
    x_max: float
    heading: int

    @property
    def width(self) -> float:
        return self.x_max - self.x_min


@dataclass(frozen=True, slots=True)
class Trace:
    """One run of the model, read-only.

    Attributes
    ----------
    params, layout
        What was simulated.
    times
        Shape ``(K,)``, strictly increasing seconds.
    positions
        Shape ``(K, N, 2)``: ``positions[k, i]`` is robot i at ``times[k]``.
    events
        In time order.
    strips
        The strips of the sweep, in the order swept.
    algorithm
        Which algorithm ran, one of :data:`ALGORITHMS`.
    """

    params: Params
    layout: Layout
    times: np.ndarray
    positions: np.ndarray
    events: tuple[Event, ...]
    strips: tuple[Strip, ...] = ()
    algorithm: str = "paper"

    def __post_init__(self) -> None:
        if self.algorithm not in ALGORITHMS:
            raise ValueError(f"algorithm {self.algorithm!r} is not one of {ALGORITHMS}")
        times = np.array(self.times, dtype=float)
        positions = np.array(self.positions, dtype=float)
        times.flags.writeable = False
        positions.flags.writeable = False
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "positions", positions)

    @property
    def n_robots(self) -> int:
        return int(self.positions.shape[1])

    def events_of(self, *kinds: str) -> list[Event]:
        return [e for e in self.events if e.kind in kinds]

    def to_json(self) -> dict[str, Any]:
        """The ``covproof.trace/1`` object; a georeferenced layout adds ``frame`` and ``local_layout``."""
        out: dict[str, Any] = {
            "schema": SCHEMA,
            "algorithm": self.algorithm,
            "parameters": self.params.to_dict(),
            "layout": self.layout.to_geojson(),
        }
        if self.layout.frame is not None:
            # GIS users read "layout" in their CRS; the model's metres stay exact beside it.
            out["layout"] = self.layout.to_map_geojson()
            out["frame"] = self.layout.frame.to_json()
            out["local_layout"] = self.layout.to_geojson()
        return out | {
            "strips": [
                {"index": s.index, "x_min": s.x_min, "x_max": s.x_max, "heading": s.heading}
                for s in self.strips
            ],
            "times": self.times.tolist(),
            "positions": self.positions.tolist(),
            "events": [e.to_json() for e in self.events],
        }


#: Types of the kind-specific event fields the checkers and the report read.
#: ``index``: a non-negative integer; ``count``: a non-negative integer;
#: ``number``: a finite number; ``number?``: a finite number or null;
#: ``pair``: ``[a, b]`` robot indices; ``robot``: a robot index; ``sign``: +1
#: or -1; ``text``: a string.
EVENT_FIELDS: dict[str, str] = {
    "strip": "index",
    "obstacle": "index",
    "depth": "count",
    "size": "count",
    "count": "count",
    "group": "pair",
    "follows": "robot",
    "heading": "sign",
    "distance": "number",
    "bearing": "number",
    "angle": "number",
    "offset": "number",
    "limit": "number",
    "needed": "number?",
    "reason": "text",
}

#: Fields an event of a kind must carry (the properties rely on them).
REQUIRED_FIELDS: dict[str, tuple[str, ...]] = {
    "split": ("group", "obstacle"),
    "rejoin": ("group",),
    "boundary_projection": ("count",),
}

#: Event kinds whose ``robots`` is exactly the split pair.
PAIR_KINDS = ("split", "rejoin")


def trace_from_json(data: Any, source: str = "<trace>") -> Trace:
    """Rebuild a trace from its JSON form, checking every field it uses.

    Types, finiteness and shapes are checked before anything is built
    (``docs/trace-schema.md``): numbers are JSON numbers (never strings or
    booleans), times and positions finite, robot indices within ``0..N-1``,
    obstacle indices within the layout, the kind-specific event fields of
    :data:`EVENT_FIELDS` of the right type.

    Raises
    ------
    InputError
        Naming the file, the field (``events[k]: group``) and the fix.
    """
    if not isinstance(data, dict):
        raise InputError(
            source,
            "a trace is a JSON object",
            fix="pass a file written by 'covproof simulate --trace'",
        )
    if data.get("schema") != SCHEMA:
        raise InputError(
            source,
            f"schema {short_repr(data.get('schema'))} is not {SCHEMA!r}",
            field="schema",
            fix="re-run 'covproof simulate' to write a current trace",
        )
    for key in ("parameters", "layout", "times", "positions", "events"):
        if key not in data:
            raise InputError(source, f"missing {key!r}", field=key, fix=_FIX)
    algorithm = data.get("algorithm", "paper")
    if algorithm not in ALGORITHMS:
        raise InputError(
            source,
            f"algorithm {algorithm!r} is not one of {', '.join(map(repr, ALGORITHMS))}",
            field="algorithm",
            fix="write 'paper' or 'rekleitis2004', or drop the field (old traces are 'paper')",
        )
    params = params_from_mapping(data["parameters"], source=f"{source}: parameters")
    layout = _trace_layout(data, source)
    times = _number_array(data["times"], source, "times", "a list of numbers")
    if times.ndim != 1 or len(times) == 0:
        raise InputError(source, "times must be a non-empty list of numbers", field="times")
    positions = _number_array(
        data["positions"], source, "positions", "a K x N x 2 array of numbers"
    )
    if positions.shape != (len(times), params.N, 2):
        raise InputError(
            source,
            f"positions have shape {positions.shape}, expected ({len(times)}, {params.N}, 2)",
            field="positions",
            fix="one [x, y] per robot (N of them) per sample time",
        )
    if len(times) > 1 and not (np.diff(times) > 0).all():
        k = int(np.argmin(np.diff(times) > 0))
        raise InputError(
            source, f"times are not strictly increasing at index {k + 1}", field="times"
        )
    if not isinstance(data["events"], list):
        raise InputError(source, "events must be a list of objects", field="events", fix=_FIX)
    context = (source, params.N, len(layout.obstacles))
    events = tuple(_event(raw, f"events[{k}]", context) for k, raw in enumerate(data["events"]))
    raw_strips = data.get("strips", [])
    if not isinstance(raw_strips, list):
        raise InputError(source, "strips must be a list of objects", field="strips", fix=_FIX)
    strips = tuple(_strip(raw, f"strips[{k}]", source) for k, raw in enumerate(raw_strips))
    return Trace(params, layout, times, positions, events, strips, algorithm)


_FIX = "see docs/trace-schema.md, or re-run 'covproof simulate --trace'"


def _number_array(raw: Any, source: str, field: str, what: str) -> np.ndarray:
    """A float array from JSON lists of numbers only (no strings, booleans, nulls, ragged rows)."""
    if isinstance(raw, np.ndarray) and raw.dtype == np.float64:
        arr = raw  # parsed from the file's text by read_json_arrays: numbers only
    elif not isinstance(raw, list):
        raise InputError(source, f"{field} must be {what}", field=field, fix=_FIX)
    else:
        try:
            arr = np.asarray(raw)
        except (ValueError, TypeError):  # ragged nesting
            raise InputError(
                source, f"{field} is ragged, not {what}", field=field, fix=_FIX
            ) from None
    # numpy reads [true, 1.5] as [1.0, 1.5]: booleans are found in the lists.
    if arr.size and (arr.dtype.kind not in "iuf" or (arr is not raw and _has_bool(raw))):
        # Strings, booleans, nulls, objects, or integers too large for int64.
        raise InputError(
            source,
            f"{field} holds values that are not numeric (strings, booleans, nulls)",
            field=field,
            fix=_FIX,
        )
    arr = arr.astype(float)
    if not np.isfinite(arr).all():
        raise InputError(source, f"{field} contains a non-finite number", field=field, fix=_FIX)
    return arr


def _event(raw: Any, where: str, context: tuple[str, int, int]) -> Event:
    source, n_robots, n_obstacles = context
    if not isinstance(raw, dict) or "t" not in raw or "kind" not in raw:
        raise InputError(source, "an event is an object with 't' and 'kind'", field=where, fix=_FIX)
    t = raw["t"]
    if not _is_number(t):
        raise InputError(
            source, f"t = {short_repr(t)} is not a finite number", field=f"{where}: t", fix=_FIX
        )
    kind = raw["kind"]
    if not isinstance(kind, str):
        raise InputError(
            source, f"kind = {short_repr(kind)} is not a string", field=where, fix=_FIX
        )
    robots = raw.get("robots", [])
    if not isinstance(robots, list) or not all(_is_index(r, n_robots) for r in robots):
        raise InputError(
            source,
            f"robots = {short_repr(robots)} is not a list of robot indices 0..{n_robots - 1}",
            field=f"{where}: robots",
            fix=_FIX,
        )
    if kind in PAIR_KINDS and len(robots) != 2:
        raise InputError(
            source,
            f"a {kind} event names its pair: robots = {short_repr(robots)} is not [j, j+1]",
            field=f"{where}: robots",
            fix=_FIX,
        )
    extra = {key: val for key, val in raw.items() if key not in ("t", "kind", "robots")}
    for key, value in extra.items():
        expected = EVENT_FIELDS.get(key)
        if expected is not None and not _has_type(value, expected, n_robots, n_obstacles, key):
            raise InputError(
                source,
                f"{key} = {short_repr(value)} is not {_DESCRIBE[expected]}",
                field=f"{where}: {key}",
                fix=_FIX,
            )
    for key in REQUIRED_FIELDS.get(kind, ()):
        if key not in raw:
            raise InputError(
                source, f"a {kind} event needs {key!r}", field=f"{where}: {key}", fix=_FIX
            )
    return Event(float(t), kind, tuple(int(r) for r in robots), extra)


_DESCRIBE = {
    "index": "a non-negative integer index",
    "count": "a non-negative integer",
    "number": "a finite number",
    "number?": "a finite number or null",
    "pair": "a pair of robot indices [a, b]",
    "robot": "a robot index",
    "sign": "+1 or -1",
    "text": "a string",
}


def _has_type(value: Any, expected: str, n_robots: int, n_obstacles: int, key: str) -> bool:
    if expected == "index" and key == "obstacle":
        return _is_index(value, n_obstacles) or value == -1  # -1: no obstacle
    if expected in ("index", "count"):
        return _is_int(value) and value >= 0
    if expected == "number":
        return _is_number(value)
    if expected == "number?":
        return value is None or _is_number(value)
    if expected == "pair":
        return (
            isinstance(value, list)
            and len(value) == 2
            and all(_is_index(r, n_robots) for r in value)
        )
    if expected == "robot":
        return _is_index(value, n_robots)
    if expected == "sign":
        return _is_int(value) and value in (1, -1)
    return isinstance(value, str)


def _strip(raw: Any, where: str, source: str) -> Strip:
    if not isinstance(raw, dict):
        raise InputError(source, "a strip is an object", field=where, fix=_FIX)
    for key in ("index", "x_min", "x_max", "heading"):
        if key not in raw:
            raise InputError(source, f"a strip needs {key!r}", field=f"{where}: {key}", fix=_FIX)
    ok = {
        "index": _is_int(raw["index"]) and raw["index"] >= 0,
        "x_min": _is_number(raw["x_min"]),
        "x_max": _is_number(raw["x_max"]),
        "heading": _is_int(raw["heading"]) and raw["heading"] in (1, -1),
    }
    for key, good in ok.items():
        if not good:
            raise InputError(
                source,
                f"{key} = {short_repr(raw[key])} is not "
                + ("+1 or -1" if key == "heading" else "a finite number"),
                field=f"{where}: {key}",
                fix=_FIX,
            )
    if not raw["x_min"] < raw["x_max"]:
        raise InputError(source, "x_min must be below x_max", field=f"{where}: x_min", fix=_FIX)
    return Strip(int(raw["index"]), float(raw["x_min"]), float(raw["x_max"]), int(raw["heading"]))


def _has_bool(raw: Any) -> bool:
    """Whether nested lists of numbers hold a boolean anywhere."""
    if isinstance(raw, list):
        if raw and not isinstance(raw[0], list):
            return any(isinstance(v, bool) for v in raw)
        return any(_has_bool(row) for row in raw)
    return isinstance(raw, bool)


def _is_int(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_index(value: Any, count: int) -> bool:
    return _is_int(value) and 0 <= value < count


def _is_number(value: Any) -> bool:
    if isinstance(value, bool) or not isinstance(value, int | float):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:  # an int beyond the float range
        return False


def _trace_layout(data: dict[str, Any], source: str) -> Layout:
    """The simulated layout, in metres: ``local_layout`` with its ``frame``, or (older traces) ``layout``."""
    if "frame" not in data:
        return layout_from_geojson(data["layout"], source=f"{source}: layout", georeferenced=False)
    if "local_layout" not in data:
        raise InputError(
            source,
            "a trace with a frame needs its local_layout (the layout in metres)",
            field="local_layout",
            fix="re-run 'covproof simulate' to write a current trace",
        )
    frame = frame_from_json(data["frame"], source=source)
    local = layout_from_geojson(
        data["local_layout"], source=f"{source}: local_layout", georeferenced=False
    )
    return Layout(local.field, local.obstacles, local.name, frame)


def load_trace(path: str | Path) -> Trace:
    """Read and check a trace file (``docs/trace-schema.md``).

    ``times`` and ``positions`` are parsed straight into numpy arrays
    (:func:`covproof.io.read_json_arrays`), so a long trace needs about the
    memory of its arrays, not of Python lists of floats.
    """
    data, arrays = read_json_arrays(path, "trace", ("times", "positions"))
    if isinstance(data, dict):
        data = {**data, **arrays}
    return trace_from_json(data, source=str(path))


def save_trace(trace: Trace, path: str | Path) -> None:
    write_json_atomic(path, trace.to_json())
