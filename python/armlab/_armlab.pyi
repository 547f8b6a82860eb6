"""Type stubs of the compiled module armlab._armlab (python/src/lib.rs). Arrays are float64
numpy arrays in SI units: rad or m for joint positions, N m or N for torques, m for positions."""

import os
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Vector = Union[Sequence[float], npt.NDArray[np.float64]]
_Path = Union[str, "os.PathLike[str]"]
_Array = npt.NDArray[np.float64]
_Set = Union[Mapping[str, Any], Sequence[str], None]

class Model:
    """A robot from URDF with its dynamic model, as ``armlab model`` builds them.

    ``model``: "generic" (RNEA, CRBA on the URDF, the default, as on the CLI) or "closed_form"
    (the hand-derived model, recognised from the robot name). ``ee``: the tool link where the
    URDF has no link named ``ee``. ``strict`` refuses link inertias that break the triangle
    inequality; ``balance_inertia`` evens them out. The loader's notes become UserWarnings."""

    def __init__(
        self,
        urdf: _Path,
        ee: Optional[str] = None,
        model: str = "generic",
        strict: bool = False,
        balance_inertia: bool = False,
    ) -> None: ...
    @property
    def name(self) -> str:
        """URDF ``<robot name>``."""
    @property
    def dof(self) -> int:
        """Number of movable joints n."""
    @property
    def joints(self) -> List[str]:
        """Movable joint names, in coordinate order."""
    @property
    def ee_link(self) -> str:
        """The tool link."""
    @property
    def kind(self) -> str:
        """"closed-form" or "generic"."""
    def mass_matrix(self, q: _Vector) -> npt.NDArray[np.float64]:
        """M(q), shape (n, n), kg m² / kg."""
    def coriolis_matrix(self, q: _Vector, qd: _Vector) -> npt.NDArray[np.float64]:
        """C(q, q̇), shape (n, n), with c = C q̇."""
    def coriolis(self, q: _Vector, qd: _Vector) -> npt.NDArray[np.float64]:
        """c = C(q, q̇) q̇, shape (n,), N m or N (as ``armlab model`` prints ``c``)."""
    def gravity(self, q: _Vector) -> npt.NDArray[np.float64]:
        """g(q), shape (n,), N m or N."""
    def rnea(self, q: _Vector, qd: _Vector, qdd: _Vector) -> npt.NDArray[np.float64]:
        """Inverse dynamics τ = M q̈ + C q̇ + g + F_v q̇, shape (n,), N m or N."""
    def rnea_derivatives(
        self, q: _Vector, qd: _Vector, qdd: _Vector
    ) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """(∂τ/∂q, ∂τ/∂q̇) of inverse dynamics (friction F_v q̇ included), each shape (n, n),
        row i the derivative of τᵢ: ``armlab model --derivatives``'s drnea_dq, drnea_dqd."""
    def forward_dynamics_derivatives(
        self, q: _Vector, qd: _Vector, tau: _Vector
    ) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """(∂q̈/∂q, ∂q̈/∂q̇, ∂q̈/∂τ = M⁻¹) of forward dynamics, each shape (n, n), row i the
        derivative of q̈ᵢ: ``armlab model --derivatives``'s dfd_dq, dfd_dqd, dfd_dtau."""
    def jacobian(self, q: _Vector) -> npt.NDArray[np.float64]:
        """The tool's geometric Jacobian in the base frame, shape (6, n), linear rows first."""
    def fk(self, q: _Vector) -> npt.NDArray[np.float64]:
        """The tool's pose in the base frame, a 4×4 homogeneous transform (m)."""
    def ik(self, x: _Vector, base: Optional[_Vector] = None) -> List[npt.NDArray[np.float64]]:
        """Every closed-form IK branch (each shape (n,)) for the tool position x (m, (3,)),
        or one damped-least-squares solution for robots without closed forms. ``base``: where
        the robot stands in the world (x is then a world position). Unreachable: InputError."""
    def report(
        self, q: _Vector, qd: Optional[_Vector] = None, qdd: Optional[_Vector] = None
    ) -> Dict[str, Any]:
        """The ``armlab model --json`` document at (q, q̇, q̈)."""

class RunResult:
    """A finished (or stopped) run. N samples, n joints."""

    @property
    def t(self) -> npt.NDArray[np.float64]:
        """Sample times, s, shape (N,)."""
    @property
    def q(self) -> npt.NDArray[np.float64]:
        """Joint positions, rad or m, shape (N, n)."""
    @property
    def qd(self) -> npt.NDArray[np.float64]:
        """Joint velocities, rad/s or m/s, shape (N, n)."""
    @property
    def q_ref(self) -> npt.NDArray[np.float64]:
        """Reference joint positions, shape (N, n)."""
    @property
    def tau(self) -> npt.NDArray[np.float64]:
        """Commanded torques or forces, N m or N, held over the following step, shape (N, n)."""
    @property
    def ee(self) -> npt.NDArray[np.float64]:
        """Tool position in the world, m, shape (N, 3)."""
    @property
    def force(self) -> npt.NDArray[np.float64]:
        """Contact force on the robot, world frame, N, shape (N, 3)."""
    @property
    def extras(self) -> Dict[str, npt.NDArray[np.float64]]:
        """The controller's recorded signals, each shape (N,)."""
    @property
    def joints(self) -> List[str]:
        """Movable joint names, in column order."""
    @property
    def summary(self) -> Dict[str, Any]:
        """The ``armlab run --json`` summary (status, metrics, final state, ...)."""
    def to_csv(self, path: Optional[_Path] = None) -> Optional[str]:
        """The CSV of ``armlab run --csv``; with ``path``, written there and None returned."""
    def __len__(self) -> int: ...

def run(
    scene: _Path, plant: Optional[str] = None, set: Sequence[str] = ..., rrd: Optional[_Path] = None
) -> RunResult: ...
def linearize_json(scene: _Path, t: Optional[float] = None, set: Sequence[str] = ...) -> str: ...
def sweep_csv(
    scene: _Path,
    vary: Sequence[str],
    jobs: int = 1,
    plant: Optional[str] = None,
    set: Sequence[str] = ...,
    shard: Optional[Tuple[int, int]] = None,
) -> Tuple[str, Optional[str]]:
    """The sweep's (or shard K/N's) CSV text and, for a shard, its sidecar JSON."""
def combinations(vary: Sequence[str]) -> int:
    """How many combinations the ``--vary`` specifications give."""
def merge_csv(parts: Sequence[Tuple[str, str, str]]) -> str:
    """Joins shard parts (name, CSV text, sidecar JSON) into the unsharded CSV text."""

class Reference:
    """The reference sample at an observation's time (world frame for a Cartesian one)."""

    @property
    def pos(self) -> _Array:
        """Joint positions (m = n) or the tool's world position, m (m = 3); shape (m,), or
        (n_worlds, m) in a VectorObservation."""
    @property
    def vel(self) -> _Array:
        """Its first derivative, shape as ``pos``."""
    @property
    def acc(self) -> _Array:
        """Its second derivative, shape as ``pos``."""
    @property
    def rotation(self) -> Optional[_Array]:
        """R_d (3, 3), world, for a pose path (``reference.orientation``); else None."""
    @property
    def space(self) -> str:
        """"joint" or "cartesian" (the scene's ``reference.space``)."""

class Observation:
    """The state at t = k·dt: row k of the run's CSV. World frame throughout. The arrays are
    read-only views that the simulation's next step overwrites: copy what you keep."""

    @property
    def t(self) -> float:
        """Time, s."""
    @property
    def done(self) -> bool:
        """The run has ended (final state, or stopped): ``step`` would raise InputError."""
    @property
    def q(self) -> _Array:
        """Joint positions, rad or m, (n,)."""
    @property
    def qd(self) -> _Array:
        """Joint velocities, rad/s or m/s, (n,)."""
    @property
    def ee_pos(self) -> _Array:
        """Tool position, world, m, (3,)."""
    @property
    def ee_rot(self) -> _Array:
        """Tool orientation, world, (3, 3)."""
    @property
    def ee_vel(self) -> _Array:
        """Tool twist, world, linear first (m/s, rad/s), (6,)."""
    @property
    def force(self) -> _Array:
        """Total contact force on the robot, world, N, (3,) (the CSV's f columns)."""
    @property
    def object_forces(self) -> _Array:
        """The force the robot receives from each scene object, world, N, (objects, 3)."""
    @property
    def ref(self) -> Reference:
        """The reference sample at ``t``."""
    @property
    def true(self) -> "Observation":
        """The true state (the plant's): where ``[sensors]`` models a channel, what the law sees
        (this observation) differs from it; without sensor models, the observation itself."""

class VectorObservation:
    """The observations of n worlds: Observation's fields with a leading n axis; ``t`` (n,)
    and ``done`` (n,) bool are arrays. Overwritten by the next step, read-only."""

    t: _Array
    done: npt.NDArray[np.bool_]
    q: _Array
    qd: _Array
    ee_pos: _Array
    ee_rot: _Array
    ee_vel: _Array
    force: _Array
    object_forces: _Array
    ref: Reference
    true: "VectorObservation"
    """The observations themselves when no scene models sensors; with ``[sensors]`` models an
    ArmlabError (a VectorSimulation keeps only what the laws sense)."""

class SimModel:
    """A simulation's internal model (``[controller.model]``, with its mass and length error)
    at the current state, WORLD frame (``Model.jacobian`` is in the base frame). Each value is
    computed once per step by the run."""

    def mass_matrix(self) -> _Array:
        """M̃(q), (n, n)."""
    def coriolis(self) -> _Array:
        """c̃ = C̃(q, q̇) q̇, (n,)."""
    def gravity(self) -> _Array:
        """g̃(q), (n,)."""
    def jacobian(self) -> _Array:
        """The tool's geometric Jacobian, world frame, (6, n), linear rows first."""
    def jdot_qd(self) -> _Array:
        """J̇ q̇ of the tool, world, (6,)."""
    def task_inertia(self) -> _Array:
        """The operational-space inertia Λ of the scene's task, (m, m)."""

class BuiltinLaw:
    """The scene's own law (``sim.builtin()``): ``tau = law(obs)``, called once per step."""

    name: str
    def __call__(self, obs: Observation) -> _Array: ...

class Simulation:
    """A scene stepped by the caller. ``reset()`` → Observation, ``step(tau)`` until
    ``obs.done``, ``close()`` → the summary dict (and the CSV / recording asked for). A
    context manager (closes on exit). ``step`` after ``done``, before ``reset``, with a wrong
    shape or a non-finite value raises InputError and records nothing. ``signals``: names of
    extra CSV columns whose values ``step(tau, signals=[..])`` passes. Dropped unclosed, it
    writes no CSV."""

    def __init__(
        self,
        scene: _Path,
        plant: Optional[str] = None,
        set: _Set = None,
        csv: Optional[_Path] = None,
        rrd: Optional[_Path] = None,
        signals: Sequence[str] = ...,
    ) -> None: ...
    def reset(
        self, q0: Optional[Sequence[float]] = None, qd0: Optional[Sequence[float]] = None
    ) -> Observation: ...
    def step(self, tau: Any, signals: Optional[Sequence[float]] = None) -> Observation:
        """Holds tau ((n,), N m or N) for one control period; returns the next observation."""
    def observation(self) -> Observation: ...
    def close(self) -> Dict[str, Any]: ...
    def builtin(self) -> BuiltinLaw: ...
    def tool_position(self, q: Sequence[float]) -> _Array:
        """The tool's world position at q (the true robot at the scene's base), (3,)."""
    def __enter__(self) -> "Simulation": ...
    def __exit__(self, *args: Any) -> bool: ...
    @property
    def model(self) -> SimModel: ...
    @property
    def dof(self) -> int: ...
    @property
    def dt(self) -> float:
        """Control period, s."""
    @property
    def steps(self) -> int:
        """Planned control periods; the run records one more row."""
    @property
    def joints(self) -> List[str]: ...
    @property
    def plant(self) -> str: ...
    @property
    def effort_limits(self) -> List[float]:
        """The URDF's effort limits, N m or N (inf where none)."""
    @property
    def reference_space(self) -> str: ...
    @property
    def force_target(self) -> Optional[Tuple[_Array, float]]:
        """(outward wall normal (3,), f_d N) of a force law, else None."""
    @property
    def status(self) -> str:
        """"running", "completed" or "stopped"."""
    @property
    def reason(self) -> Optional[str]: ...
    @property
    def signals(self) -> List[str]: ...

class VectorSimulation:
    """n worlds of one scene, each with its own overrides (``set``: one dict for all or a list
    of n), stepped together on a thread pool with the GIL released (``threads``: the pool's
    size; 1 steps them one after another). ``step(tau)`` takes (n, dof); rows of ended worlds
    are ignored. ``status`` / ``reasons`` report each world; the others go on."""

    def __init__(
        self,
        scene: _Path,
        n: int,
        plant: Optional[str] = None,
        set: Union[_Set, Sequence[Mapping[str, Any]]] = None,
        threads: Optional[int] = None,
    ) -> None: ...
    def reset(self) -> VectorObservation: ...
    def step(self, tau: Any) -> VectorObservation: ...
    def observation(self) -> VectorObservation: ...
    def close(self) -> List[Optional[Dict[str, Any]]]: ...
    @property
    def status(self) -> List[str]:
        """Each world's: "running", "completed", "stopped" or "failed"."""
    @property
    def reasons(self) -> List[Optional[str]]: ...
    @property
    def n(self) -> int: ...
    @property
    def dof(self) -> int: ...
    def __len__(self) -> int: ...

def _bench_rust_steps(
    scene: _Path, plant: str, set: Sequence[str], tau: Sequence[float], steps: int
) -> float:
    """µs per Run::step_with in Rust (the benchmark's baseline)."""
