"""armlab from Python: the robot models of ``armlab model``, scene runs (``armlab run``) and
sweeps (``armlab sweep``), with numpy arrays in SI units (rad, m, s, N, N m).

>>> import armlab
>>> arm = armlab.Model("urdf/planar2.urdf")
>>> arm.mass_matrix([0.3, -0.2])              # (2, 2), kg m^2
>>> r = armlab.run("scenes/planar2_hold.toml", plant="analytic", set={"controller.kp": 100.0})
>>> r.q.shape, r.summary["status"]
>>> rows = armlab.sweep("scenes/planar2_hold.toml", vary={"controller.model.mass_scale": [1.1, 1.2]})
>>> lin = armlab.linearize("scenes/scara3_compliance_equal.toml")  # eigenvalues, stable, ..

Your own controller, stepped from Python (:class:`Simulation`; :class:`VectorSimulation` steps n
worlds at once; ``armlab.gym.ArmlabEnv`` is a Gymnasium environment):

>>> with armlab.Simulation("scenes/scara3_compliance_equal.toml", plant="rapier") as sim:
...     obs = sim.reset()
...     while not obs.done:
...         J = sim.model.jacobian()[:3]                 # world frame, at the current state
...         f = 100.0 * (obs.ref.pos - obs.ee_pos) - 20.0 * (J @ obs.qd)
...         obs = sim.step(sim.model.gravity() + J.T @ f)
...     summary = sim.close()
>>> r = armlab.run("scenes/scara3_pd_gravity.toml", controller=lambda obs, model: ...)

Errors raise :class:`InputError` (bad input, also a ``ValueError``) or :class:`ArmlabError`,
with the command line's one-line message. Runs and sweeps release the GIL.
"""

from __future__ import annotations

import csv as _csv
import io as _io
import json as _json
import math as _math
import os as _os
from typing import Any, Callable, Iterable, Iterator, Mapping, Optional, Sequence, Union

from ._armlab import (
    BuiltinLaw,
    Model,
    Observation,
    Reference,
    RunResult,
    SimModel,
    Simulation,
    VectorObservation,
    VectorSimulation,
    __version__,
)
from ._armlab import linearize_json as _linearize_json
from ._armlab import run as _run
from ._armlab import sweep_csv as _sweep_csv
from ._errors import ArmlabError, InputError

__all__ = [
    "ArmlabError",
    "InputError",
    "Model",
    "Observation",
    "Reference",
    "RunResult",
    "Simulation",
    "VectorObservation",
    "VectorSimulation",
    "SweepResult",
    "linearize",
    "run",
    "sweep",
    "__version__",
]

PathLike = Union[str, "_os.PathLike[str]"]


def _toml_value(value: Any) -> str:
    """A Python value as the TOML text ``--set`` takes (strings pass as written, like on the
    command line, so ``"pd"`` and ``"[1, 2]"`` both work; inside a list they are quoted)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return value
    if isinstance(value, int):
        return str(int(value))
    if isinstance(value, float):  # also numpy.float64, whose repr() is "np.float64(..)"
        value = float(value)
        if _math.isnan(value):
            return "nan"
        if _math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if hasattr(value, "tolist"):  # numpy arrays and scalars
        return _toml_value(value.tolist())
    if isinstance(value, (list, tuple)):
        # Inside an array a string must be a TOML string: quoted (JSON's escapes are TOML's).
        return "[" + ", ".join(
            _json.dumps(v) if isinstance(v, str) else _toml_value(v) for v in value
        ) + "]"
    raise InputError(f"cannot write {value!r} ({type(value).__name__}) as a scene value")


def _set_args(set: Union[Mapping[str, Any], Iterable[str], None]) -> list:
    if set is None:
        return []
    if isinstance(set, Mapping):
        return [f"{k}={_toml_value(v)}" for k, v in set.items()]
    return [str(s) for s in set]


def _vary_args(vary: Union[Mapping[str, Any], Iterable[str]]) -> list:
    """``{"key": [v1, v2]}`` (or ``{"key": "v1,v2"}``, or ``["key=v1,v2", ..]``) as the
    ``--vary`` arguments of the command line."""
    if isinstance(vary, Mapping):
        out = []
        for key, values in vary.items():
            if isinstance(values, str):
                out.append(f"{key}={values}")
            else:
                out.append(f"{key}=" + ",".join(_toml_value(v) for v in values))
        return out
    return [str(v) for v in vary]


def _vary_specs(vary: Union[Mapping[str, Any], Iterable[str]]) -> list:
    """The sweep's ``vary`` for the extension: ``(key, [value texts])`` for a dict whose values
    are a list (each value one combination, commas and all), else the ``--vary`` text."""
    if isinstance(vary, Mapping):
        out: list = []
        for key, values in vary.items():
            if isinstance(values, str):
                out.append(f"{key}={values}")
            else:
                out.append((str(key), [_toml_value(v) for v in values]))
        return out
    return [str(v) for v in vary]


def _default_jobs() -> int:
    try:
        return max(1, len(_os.sched_getaffinity(0)))
    except AttributeError:
        return _os.cpu_count() or 1


def run(
    scene: PathLike,
    plant: Optional[str] = None,
    set: Union[Mapping[str, Any], Iterable[str], None] = None,
    rrd: Optional[PathLike] = None,
    controller: Optional[Callable[..., Any]] = None,
) -> RunResult:
    """Runs a scene file like ``armlab run SCENE [--plant P] [--set k=v].. [--rrd PATH]``.

    ``plant`` is "rapier" or "analytic" (default: the scene's ``plant.kind``); ``set`` maps
    scene keys to values (``{"controller.kp": 100.0}``). The result has numpy columns ``t``
    (N,), ``q``, ``qd``, ``q_ref``, ``tau`` (N, n), ``ee``, ``force`` (N, 3), the summary dict of
    ``armlab run --json`` and ``to_csv()``. A run stopped by numerical trouble is returned with
    ``summary["status"] == "stopped"`` and what it recorded until then.

    ``controller=fn`` replaces the scene's law by a Python callable ``fn(obs, model) -> tau``
    (the :class:`Simulation` loop: ``obs`` an :class:`Observation`, ``model`` the internal model
    at that state, ``tau`` (n,)), called once per control period; it may return
    ``(tau, {"name": value, ..})``, whose values become extra columns (``extras``, the CSV) under
    the names of its first call."""
    if controller is None:
        return _run(
            _os.fspath(scene),
            plant,
            _set_args(set),
            None if rrd is None else _os.fspath(rrd),
        )
    return _run_callable(scene, plant, set, rrd, controller)


def linearize(
    scene: PathLike,
    at: str = "equilibrium",
    t: Optional[float] = None,
    set: Union[Mapping[str, Any], Iterable[str], None] = None,
) -> dict:
    """Linearises a scene's closed loop like ``armlab linearize SCENE [--t T] [--set k=v].. --json``.

    About the equilibrium (``at="equilibrium"``, the closed loop's rest state for the scene's
    hold reference) or, with ``t``, about the analytic run's state at ``t`` seconds. Returns the
    command's JSON as a dict: ``eigenvalues`` ([re, im] of the sampled loop that runs, z),
    ``stable`` (every |z| < 1), ``margin`` (the largest |z|), ``continuous`` (``eigenvalues``,
    ``damping_ratios``, ``natural_frequencies``, ``stable``, ``margin``; None when a sensor delay
    makes the loop sampled-only), ``sampled`` (``period``, ``eigenvalues``, ``magnitudes``,
    ``damping_ratios``, ``natural_frequencies``), ``state_names``, ``dropped_states`` and
    ``operating_point``. A scene without an equilibrium, or a law that cannot be linearised,
    raises :class:`InputError`."""
    if at != "equilibrium":
        raise InputError(f"--at: expected 'equilibrium' (or t=T for a run's state), got {at!r}")
    return _json.loads(
        _linearize_json(_os.fspath(scene), None if t is None else float(t), _set_args(set))
    )


def _split(out: Any) -> tuple:
    if isinstance(out, tuple) and len(out) == 2 and isinstance(out[1], Mapping):
        return out[0], out[1]
    return out, None


def _run_callable(scene, plant, set, rrd, controller) -> RunResult:
    path = _os.fspath(scene)
    sets = _set_args(set)
    # The signal columns are fixed before a run starts: the first call, on a probe run at the
    # initial state, names them. The run proper starts from that same state and uses that
    # first torque for its first period (the law is not called twice for t = 0).
    probe = Simulation(path, plant=plant, set=sets, _trace=rrd is None)
    obs = probe.reset()
    tau, signals = _split(controller(obs, probe.model))
    names = list(signals) if signals else []
    if names or rrd is not None:
        probe.close()
        sim = Simulation(path, plant=plant, set=sets, rrd=rrd, signals=names, _trace=True)
        obs = sim.reset()
    else:
        sim = probe
    try:
        while not obs.done:
            if names:
                if signals is None or list(signals) != names:
                    raise InputError(
                        f"controller: returned signals {list(signals or [])}, expected {names} "
                        "(the names of its first call, in that order)"
                    )
                obs = sim.step(tau, [float(v) for v in signals.values()])
            else:
                if signals:
                    raise InputError(
                        f"controller: returned signals {list(signals)} after a first call "
                        "without any"
                    )
                obs = sim.step(tau)
            if obs.done:
                break
            tau, signals = _split(controller(obs, sim.model))
        return sim._result()
    finally:
        sim.close()


class SweepResult(Sequence):
    """The rows of a sweep, one dict per combination in index order (first ``vary`` key
    slowest): ``index`` (int), the varied keys (as written), ``plant``, ``status``, ``error``
    (str or None), then the per-joint figures (``steady_state_error.joint1``, ... in rad, m, s,
    N m; float or None) and the final recorded signals. ``csv`` is the file ``armlab sweep
    --csv`` writes, byte for byte."""

    def __init__(self, csv: str, keys: Sequence[str]):
        self.csv = csv
        self.keys = list(keys)
        reader = _csv.reader(_io.StringIO(csv, newline=""))
        self.header = next(reader)
        fixed = 4 + len(self.keys)
        self.rows = []
        for record in reader:
            row: dict = {"index": int(record[0])}
            for name, cell in zip(self.header[1:fixed], record[1:fixed]):
                row[name] = cell
            row["error"] = row["error"] or None
            for name, cell in zip(self.header[fixed:], record[fixed:]):
                row[name] = float(cell) if cell != "" else None
            self.rows.append(row)

    def __getitem__(self, i):  # type: ignore[override]
        return self.rows[i]

    def __len__(self) -> int:
        return len(self.rows)

    def __iter__(self) -> Iterator[dict]:
        return iter(self.rows)

    def __eq__(self, other: object) -> bool:
        if isinstance(other, SweepResult):
            return self.csv == other.csv
        return NotImplemented

    def __repr__(self) -> str:
        return f"armlab.SweepResult({len(self.rows)} rows, keys={self.keys})"

    def failures(self) -> int:
        """How many rows did not complete."""
        return sum(1 for r in self.rows if r["status"] != "completed")

    def to_csv(self, path: Optional[PathLike] = None) -> Optional[str]:
        """The CSV text, or with ``path`` written there (and None returned)."""
        if path is None:
            return self.csv
        with open(path, "w", newline="") as f:
            f.write(self.csv)
        return None


def _keys_of(specs: Sequence[Any]) -> list:
    return [s[0] if isinstance(s, tuple) else s.split("=", 1)[0].strip() for s in specs]


def sweep(
    scene: PathLike,
    vary: Union[Mapping[str, Any], Iterable[str]],
    jobs: Optional[int] = None,
    plant: Optional[str] = None,
    set: Union[Mapping[str, Any], Iterable[str], None] = None,
) -> SweepResult:
    """Runs every combination of the ``vary`` values like ``armlab sweep SCENE --vary ..``
    on ``jobs`` threads (default: the available cores), GIL released. A combination that
    fails is a row with its error. See :class:`SweepResult`; :func:`armlab.ray.sweep` runs
    the same sweep on a Ray cluster."""
    specs = _vary_specs(vary)
    text, _ = _sweep_csv(
        _os.fspath(scene),
        specs,
        jobs if jobs is not None else _default_jobs(),
        plant,
        _set_args(set),
        None,
    )
    return SweepResult(text, _keys_of(specs))
