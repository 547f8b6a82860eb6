"""Type stubs of the compiled module armlab._armlab (python/src/lib.rs). Arrays are float64
numpy arrays in SI units: rad or m for joint positions, N m or N for torques, m for positions."""

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

_Vector = Union[Sequence[float], npt.NDArray[np.float64]]
_Path = Union[str, "os.PathLike[str]"]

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
