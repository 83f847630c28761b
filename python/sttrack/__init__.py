"""sttrack: spatiotemporal trajectory tracking of vehicles, from Python.

A thin layer over the Rust crates ``sttrack`` and ``sttrack_io`` (the library calls of the
``sttrack`` command-line tool): tables come back as pandas DataFrames with the columns of the
CSV files the tool writes, settings are the tool's ``key=value`` keys (``sttrack settings``
lists them), and failures raise :class:`SttrackError` subclasses carrying the tool's one-line
messages.

Units are SI (metres, seconds, radians, m/s), positions ENU, heading counter-clockwise from
east, errors actual − target (lead positive, left positive).
"""

from __future__ import annotations

import json
import math
import os
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import pandas as pd

from . import _native
from ._native import (
    EvaluationError,
    OutputError,
    RoadError,
    ScenarioError,
    SimulationError,
    SttrackError,
    SweepError,
)

__version__: str = _native.__version__

__all__ = [
    "Evaluation",
    "EvaluationError",
    "OutputError",
    "Road",
    "RoadError",
    "Run",
    "ScenarioError",
    "SimulationError",
    "SttrackError",
    "SweepError",
    "evaluate",
    "load_road",
    "plan",
    "read_trajectory",
    "simulate",
    "sweep",
]

#: Names of the ``longitudinal_class`` codes of ``errors.csv``, in code order.
LONGITUDINAL_CLASSES: Tuple[str, ...] = ("lead", "lag", "on_time")
#: Names of the ``lateral_class`` codes of ``errors.csv``, in code order.
LATERAL_CLASSES: Tuple[str, ...] = ("left", "right", "on_line")

Settings = Union[None, Mapping[str, Any], Sequence[str]]
Table = Union[pd.DataFrame, Mapping[str, Any]]


def _text(value: Any) -> str:
    """A Python value as the command line's text: booleans lower-case, floats in their
    shortest round-trip form, sequences comma-separated."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple, np.ndarray)):
        return ",".join(_text(v) for v in value)
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    return str(value)


def _sets(settings: Settings) -> List[str]:
    """``set=`` as ``key=value`` texts: a mapping ``{key: value}`` or a sequence of
    ``"key=value"`` strings (applied in order, like repeated ``--set``)."""
    if settings is None:
        return []
    if isinstance(settings, str):
        return [settings]
    if isinstance(settings, Mapping):
        return [f"{k}={_text(v)}" for k, v in settings.items()]
    return [str(s) for s in settings]


def _frame(columns: Mapping[str, np.ndarray]) -> pd.DataFrame:
    """A DataFrame over the arrays the native module handed over (no further copy where
    pandas can avoid one)."""
    return pd.DataFrame(dict(columns), copy=False)


def _errors_frame(columns: Mapping[str, np.ndarray]) -> pd.DataFrame:
    cols = dict(columns)
    cols["longitudinal_class"] = pd.Categorical.from_codes(
        cols["longitudinal_class"].astype(np.int8), categories=list(LONGITUDINAL_CLASSES)
    )
    cols["lateral_class"] = pd.Categorical.from_codes(
        cols["lateral_class"].astype(np.int8), categories=list(LATERAL_CLASSES)
    )
    return pd.DataFrame(cols, copy=False)


def _f64(values: Any) -> np.ndarray:
    """A contiguous float64 1-D array (no copy when the input already is one)."""
    return np.ascontiguousarray(np.asarray(values, dtype=np.float64).reshape(-1))


class Road:
    """A road alignment read by :func:`load_road`: stations in metres along the road, poses in
    ENU metres with the heading in radians counter-clockwise from east and the curvature in
    1/m (positive turning left)."""

    def __init__(self, native: "_native.Road") -> None:
        self._native = native

    @property
    def length(self) -> float:
        """Length of the road, m."""
        return self._native.length

    @property
    def start_station(self) -> float:
        """Station of the road's start, m (e.g. 5000.0 for a stretch from K5+000)."""
        return self._native.start_station

    @property
    def end_station(self) -> float:
        """Station of the road's end, m."""
        return self._native.end_station

    def pose_at(self, s: Any) -> Tuple[Any, Any, Any, Any]:
        """``(x, y, heading, curvature)`` at station(s) ``s`` (m): floats for a scalar, numpy
        arrays for an array. Every station must lie in ``start_station..end_station`` (both
        included): NaN or a station outside raises :class:`ValueError` naming it (with its
        index ``s[i]`` for an array) and the road's stations, never a clamped pose. Clip
        first (``np.clip(s, road.start_station, road.end_station)``) to get the end poses."""
        arr = _f64(s)
        scalar = np.ndim(s) == 0
        out = self._native.pose_at(arr, scalar)
        if scalar:
            return tuple(float(a[0]) for a in out)  # type: ignore[return-value]
        return out

    def project(self, x: Any, y: Any) -> Tuple[Any, Any]:
        """``(station, offset)`` of point(s) ``(x, y)`` projected onto the road: the station of
        the foot point (m) and the signed lateral offset (m, left positive); NaN where a point
        has no foot point (beyond an end)."""
        xs, ys = _f64(x), _f64(y)
        s, o = self._native.project(xs, ys)
        if np.ndim(x) == 0 and np.ndim(y) == 0:
            return float(s[0]), float(o[0])
        return s, o

    def stakeout(self, step: float = 1.0) -> pd.DataFrame:
        """The stakeout table of ``sttrack alignment stakeout --step STEP``: columns
        ``station, x, y, heading, curvature`` at every multiple of ``step`` (m) plus the road's
        ends and element boundaries, in full precision (the command prints them rounded to
        4, 6, 6, 10 and 10 decimals)."""
        return _frame(self._native.stakeout(float(step)))

    def __repr__(self) -> str:
        return repr(self._native)


def load_road(path: Union[str, os.PathLike], **opts: Any) -> Road:
    """Reads a road file (.JD/.ICD PI tables, LandXML, OpenDRIVE .xodr, CommonRoad, path CSV).

    Options are the ``[road]`` keys of a scenario: ``format`` (``jd``, ``icd``, ``landxml``,
    ``xodr``, ``csv``; default from the extension), ``road`` (OpenDRIVE road id as a string or
    an integer, ``road="40"`` or ``road=40``, or a LandXML alignment name), ``lane``
    (OpenDRIVE lane id, positive left), ``route`` (road ids in travel order, a list such as
    ``["39", "1190", "40"]`` or ``[39, 1190, 40]``), ``from_station`` and ``to_station`` (m,
    or text with a unit such as ``"5km"``). Raises :class:`ScenarioError` naming the argument
    for an unknown option or bad value (``load_road(lane='left'): ...``) and
    :class:`RoadError` for a file that cannot be read.
    """
    pairs = [(str(k), _option(v)) for k, v in opts.items()]
    return Road(_native.load_road(os.fspath(path), pairs))


def _option(value: Any) -> Any:
    """A ``load_road`` option as the native layer takes it: numpy scalars and arrays as plain
    Python numbers and lists, everything else as it is (an id ``"40"`` or ``40``, a route
    ``["39", "1190", "40"]``, a station ``2500.0`` or ``"5km"``)."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    return value


def plan(scenario: str, set: Settings = None) -> pd.DataFrame:
    """The target trajectory of a scenario (built-in name, see ``sttrack scenarios``, or a
    scenario TOML file) with ``key=value`` overrides: the columns of ``sttrack plan``'s CSV,
    ``t, x, y, v, heading, acceleration, curvature, s`` (NaN where a value is absent)."""
    return _frame(_native.plan(os.fspath(scenario), _sets(set)))


class _Judged:
    """What a run and an evaluation share: the ``summary.json`` content and ``errors.csv``."""

    def __init__(self, native: Any) -> None:
        self._native = native
        self._summary: Optional[Dict[str, Any]] = None

    @property
    def summary(self) -> Dict[str, Any]:
        """The ``summary.json`` content as a dict (format, inputs, settings, statistics)."""
        if self._summary is None:
            self._summary = json.loads(self._native.summary_json())
        return self._summary

    @property
    def errors(self) -> pd.DataFrame:
        """``errors.csv``: the judgement per judged actual sample (classes as categoricals)."""
        return _errors_frame(self._native.errors())


class Run(_Judged):
    """A closed-loop run from :func:`simulate`: the tables and summary of the run directory
    ``sttrack simulate`` writes."""

    @property
    def name(self) -> str:
        """The scenario's name."""
        return self._native.name

    @property
    def status(self) -> str:
        """How the run ended: ``completed``, or why it diverged."""
        return self._native.status

    @property
    def completed(self) -> bool:
        """Whether the run completed (a diverged run still has its tables)."""
        return self._native.completed

    @property
    def settings(self) -> Dict[str, Any]:
        """The ``run.json`` content as a dict (controller, vehicle and simulation settings)."""
        return json.loads(self._native.run_json())

    @property
    def target(self) -> pd.DataFrame:
        """``target.csv``: the planned target."""
        return _frame(self._native.target())

    @property
    def actual(self) -> pd.DataFrame:
        """``actual.csv``: the driven trajectory with yaw rate, steering and commands."""
        return _frame(self._native.actual())

    @property
    def control(self) -> pd.DataFrame:
        """``control.csv``: every controller term per control step."""
        return _frame(self._native.control())

    def write(self, dir: Union[str, os.PathLike]) -> None:
        """Writes the run directory of ``sttrack simulate --no-plots`` (``target.csv``,
        ``actual.csv``, ``errors.csv``, ``summary.json``, ``control.csv``, ``run.json``) into
        ``dir``, all files or none."""
        self._native.write(os.fspath(dir))

    def __repr__(self) -> str:
        return f"Run({self.name!r}, status={self.status!r})"


def simulate(scenario: str, controller: Optional[str] = "paper", set: Settings = None) -> Run:
    """Drives the simulated vehicle along a scenario's target, as ``sttrack simulate``.

    ``controller`` is a controller preset name (``sttrack settings`` lists the presets; ``None``
    keeps the scenario's own), ``set`` the ``--set`` overrides as ``{key: value}`` or
    ``["key=value", ...]`` (e.g. ``{"seed": 7, "dt": 0.02, "vehicle": "bmw320i"}``). Raises
    :class:`ScenarioError` for a bad scenario or setting and :class:`SimulationError` when the
    run cannot start; a diverged run is returned (see :attr:`Run.status`).
    """
    return Run(_native.simulate(os.fspath(scenario), controller, _sets(set)))


class Evaluation(_Judged):
    """A judgement from :func:`evaluate`: the ``summary.json`` (:attr:`summary`) and
    ``errors.csv`` (:attr:`errors`) of ``sttrack evaluate``."""


_TRAJECTORY_COLUMNS = ("t", "x", "y", "v", "heading", "acceleration", "curvature", "s")


def _trajectory_arrays(table: Table, name: str) -> Dict[str, np.ndarray]:
    if isinstance(table, pd.DataFrame):
        cols = {c: table[c].to_numpy(dtype=np.float64) for c in _TRAJECTORY_COLUMNS if c in table}
    elif isinstance(table, Mapping):
        cols = {c: table[c] for c in _TRAJECTORY_COLUMNS if c in table}
    else:
        raise TypeError(f"{name}: expected a DataFrame or a dict of arrays, got {type(table).__name__}")
    return {c: _f64(v) for c, v in cols.items()}


def evaluate(
    target: Table,
    actual: Table,
    *,
    threshold: Union[float, str] = 0.5,
    target_name: str = "target",
    actual_name: str = "actual",
) -> Evaluation:
    """Judges an actual trajectory against its target, as ``sttrack evaluate``.

    ``target`` and ``actual`` are DataFrames or dicts of numpy arrays with the trajectory CSV
    columns: ``t`` (s), ``x``, ``y`` (m) required; ``v`` (m/s) and ``heading`` (rad) both or
    neither (then derived from the positions); ``acceleration``, ``curvature``, ``s``
    optional. Float64 contiguous arrays are read in place (no copy). ``threshold`` is the
    lead/lag class threshold (m, or text with a unit such as ``"50cm"``; the paper's 0.5 m by
    default); the names label the inputs in the summary and in messages.
    """
    if isinstance(threshold, str):
        threshold_m = _native_length(threshold)
    else:
        threshold_m = float(threshold)
    t = _trajectory_arrays(target, target_name)
    a = _trajectory_arrays(actual, actual_name)
    return Evaluation(_native.evaluate(t, a, threshold_m, target_name, actual_name))


def read_trajectory(
    path: Union[str, os.PathLike],
    *,
    positions: str = "auto",
    origin: Optional[Tuple[float, ...]] = None,
    topic: Optional[str] = None,
    obstacle: Optional[str] = None,
) -> pd.DataFrame:
    """Reads a recorded drive (trajectory CSV, ROS 2 MCAP log, CommonRoad obstacle) as
    ``sttrack evaluate`` reads its inputs, into the trajectory CSV columns with ``t`` in
    absolute seconds (exact to the nanosecond for clocks below about 104 days, such as boot
    times). ``positions`` is ``auto`` (x/y when present, else latitude/longitude), ``enu`` or
    ``latlon``; latitude/longitude are converted to ENU about ``origin`` ``(lat°, lon°[, h m])``
    (default: the first row). The origin used is in ``df.attrs["origin"]``: pass it to read a
    second file into the same frame.
    """
    o = None
    if origin is not None:
        o = (float(origin[0]), float(origin[1]), float(origin[2]) if len(origin) > 2 else 0.0)
    cols, used = _native.read_trajectory(os.fspath(path), positions, o, topic, obstacle)
    df = _frame(cols)
    df.attrs["origin"] = used
    return df


def _native_length(text: str) -> float:
    """A length with a unit suffix (``"0.5m"``, ``"50cm"``) in metres."""
    return _native.parse_length(text)


def _run_chunk(scenario: str, grid: str, sets: List[str], shard: Optional[str], indices: List[int]):
    """One Ray task: the cases ``indices`` of the sweep, on one thread."""
    return _native.SweepPlan(scenario, grid, sets, shard).run(indices, 1)


def _chunks(indices: List[int], n: int) -> List[List[int]]:
    size = max(1, math.ceil(len(indices) / max(1, n)))
    return [indices[i : i + size] for i in range(0, len(indices), size)]


def sweep(
    scenario: str,
    grid: str,
    executor: Optional[str] = None,
    shard: Optional[str] = None,
    *,
    set: Settings = None,
    threads: int = 0,
    chunks: Optional[int] = None,
) -> pd.DataFrame:
    """Runs a scenario over a grid of parameters, as ``sttrack sweep``, and returns the rows
    and values of its ``results.csv``: ``case, case_id, case_seed``, one column per grid key,
    ``status``, ``error`` and the metrics (NaN where missing), in case order.

    ``grid`` is the ``--grid`` text (``"controller=paper,stanley; seed=1..4"``), ``shard``
    ``"i/n"`` for the cases whose index mod n is i, ``set`` the fixed overrides. With
    ``executor=None`` the cases run in this process on ``threads`` worker threads (0: one per
    core). With ``executor="ray"`` they run as Ray tasks, ``chunks`` chunks of cases (default
    four per CPU of the cluster), on the cluster ``ray.init()`` connects to (a local one when
    none is running and Ray is not initialised yet); every case is seeded from its own
    parameters, so the table is the same either way.
    """
    sets = _sets(set)
    scenario = os.fspath(scenario)
    plan_ = _native.SweepPlan(scenario, grid, sets, shard)
    indices = plan_.indices()
    if executor is None:
        rows = plan_.run(indices, int(threads))
    elif executor == "ray":
        rows = _run_on_ray(scenario, grid, sets, shard, indices, chunks)
    else:
        raise ValueError(f"executor must be None or 'ray', got {executor!r}")
    return pd.DataFrame({name: values for name, values in plan_.table(rows)})


def _run_on_ray(scenario, grid, sets, shard, indices, chunks):
    try:
        import ray
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError("executor='ray' needs Ray: pip install 'sttrack[ray]' (or pip install ray)") from e
    if not ray.is_initialized():
        ray.init()
    n = chunks if chunks is not None else 4 * max(1, int(ray.cluster_resources().get("CPU", 1)))
    task = ray.remote(num_cpus=1)(_run_chunk)
    refs = [task.remote(scenario, grid, sets, shard, c) for c in _chunks(indices, n)]
    return [row for part in ray.get(refs) for row in part]
