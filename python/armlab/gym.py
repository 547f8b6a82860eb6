"""A Gymnasium environment over :class:`armlab.Simulation` (needs the optional extra:
``pip install "./python[gym]"``).

>>> from armlab.gym import ArmlabEnv
>>> env = ArmlabEnv("scenes/scara3_compliance_equal.toml", plant="analytic")
>>> obs, info = env.reset(seed=0)
>>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

- **Action**: joint torques (N m) or forces (N), a float64 ``Box`` bounded by the URDF's effort
  limits (``inf`` where a joint has none); an action outside them is clipped to them before it
  is applied, and held for one control period like every armlab torque.
- **Observation** (``observation="dict"``, the default): a ``Dict`` of float64 ``Box`` es, copies
  (unlike :class:`armlab.Simulation`'s arrays, they are not overwritten by the next step):
  ``q``, ``qd`` (n,), ``ee_pos`` (3,), ``ee_rot`` (3, 3), ``ee_vel`` (6,), ``force`` (3,) and the
  reference sample ``ref_pos``, ``ref_vel``, ``ref_acc`` (m,): joint space (m = n) or Cartesian
  (m = 3) as the scene's ``reference.space`` says; world frame throughout.
  ``observation="flat"``: the same values in one (2n + 3 + 9 + 6 + 3 + 3m,) ``Box`` in that order
  (``ee_rot`` row by row); ``env.flat_names`` names its entries.
- **Reward** (default): minus the tool's distance to its reference position (m): the Cartesian
  reference itself, or for a joint-space reference the tool position at the reference joints;
  for a scene whose law has a force target (``controller.fd`` of the force laws) also minus
  ``|n·f − f_d|`` (N) with n the wall's normal. ``reward=fn`` replaces it:
  ``fn(obs, action) -> float`` with ``obs`` the :class:`armlab.Observation` after the step.
- **Episode**: ``truncated`` when the scene's duration is reached (a time limit), ``terminated``
  when the run stopped (numerical trouble: the state blew up); ``info["status"]`` says which,
  ``info["t"]`` is the time. ``reset(options={"q0": .., "qd0": ..})`` starts elsewhere. The
  simulation is deterministic: ``seed`` only seeds ``self.np_random`` (and the spaces).
"""

from __future__ import annotations

from typing import Any, Callable, Dict, Mapping, Optional, Tuple

import numpy as np

try:
    import gymnasium as _gym
    from gymnasium import spaces as _spaces
except ImportError as e:  # pragma: no cover - depends on the extra
    raise ImportError(
        'armlab.gym needs gymnasium: pip install "armlab[gym]" (from the clone: "./python[gym]")'
    ) from e

from . import Simulation

__all__ = ["ArmlabEnv"]

_FIELDS = ("q", "qd", "ee_pos", "ee_rot", "ee_vel", "force", "ref_pos", "ref_vel", "ref_acc")


class ArmlabEnv(_gym.Env):
    """One armlab scene as a Gymnasium environment (see the module's documentation)."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        scene,
        reward: Optional[Callable[[Any, np.ndarray], float]] = None,
        plant: Optional[str] = None,
        set: Optional[Mapping[str, Any]] = None,
        observation: str = "dict",
    ):
        if observation not in ("dict", "flat"):
            from . import InputError

            raise InputError(f"observation={observation!r}: expected 'dict' or 'flat'")
        self._sim = Simulation(scene, plant=plant, set=set)
        self._reward = reward
        self._flat = observation == "flat"
        first = self._sim.reset()
        n, m = self._sim.dof, first.ref.pos.shape[0]
        self._shapes: Dict[str, Tuple[int, ...]] = {
            "q": (n,), "qd": (n,), "ee_pos": (3,), "ee_rot": (3, 3), "ee_vel": (6,),
            "force": (3,), "ref_pos": (m,), "ref_vel": (m,), "ref_acc": (m,),
        }
        effort = np.asarray(self._sim.effort_limits, dtype=np.float64)
        self.action_space = _spaces.Box(-effort, effort, dtype=np.float64)
        if self._flat:
            size = sum(int(np.prod(s)) for s in self._shapes.values())
            self.observation_space = _spaces.Box(-np.inf, np.inf, (size,), dtype=np.float64)
        else:
            self.observation_space = _spaces.Dict(
                {k: _spaces.Box(-np.inf, np.inf, s, dtype=np.float64)
                 for k, s in self._shapes.items()}
            )
        self.flat_names = [
            name if len(s) == 1 and s[0] == 1 else f"{name}[{i}]"
            for name, s in self._shapes.items()
            for i in range(int(np.prod(s)))
        ]
        self._cartesian = self._sim.reference_space == "cartesian"
        self._force_target = self._sim.force_target
        self._obs = first

    # -- conversions --------------------------------------------------------------------------

    def _observation(self, obs):
        values = {
            "q": obs.q, "qd": obs.qd, "ee_pos": obs.ee_pos, "ee_rot": obs.ee_rot,
            "ee_vel": obs.ee_vel, "force": obs.force,
            "ref_pos": obs.ref.pos, "ref_vel": obs.ref.vel, "ref_acc": obs.ref.acc,
        }
        if self._flat:
            return np.concatenate([values[k].ravel() for k in _FIELDS])
        return {k: np.array(values[k], dtype=np.float64) for k in _FIELDS}

    def default_reward(self, obs) -> float:
        """Minus the tool's tracking error (m), and minus the force error (N) with a force target."""
        if self._cartesian:
            target = obs.ref.pos[:3]
        else:
            target = self._sim.tool_position(obs.ref.pos)
        reward = -float(np.linalg.norm(obs.ee_pos - target))
        if self._force_target is not None:
            normal, fd = self._force_target
            reward -= abs(float(np.dot(normal, obs.force)) - fd)
        return reward

    # -- the Gymnasium API --------------------------------------------------------------------

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        options = options or {}
        self._obs = self._sim.reset(q0=options.get("q0"), qd0=options.get("qd0"))
        return self._observation(self._obs), {"t": self._obs.t, "status": "running"}

    def step(self, action):
        tau = np.clip(np.asarray(action, dtype=np.float64), self.action_space.low,
                      self.action_space.high)
        obs = self._sim.step(tau)
        self._obs = obs
        reward = self._reward(obs, tau) if self._reward is not None else self.default_reward(obs)
        status = self._sim.status
        terminated = status == "stopped"
        truncated = status == "completed"
        info = {"t": obs.t, "status": status}
        if terminated:
            info["reason"] = self._sim.reason
        return self._observation(obs), float(reward), terminated, truncated, info

    def close(self):
        self._sim.close()

    @property
    def simulation(self) -> Simulation:
        """The :class:`armlab.Simulation` underneath (its ``model`` is the internal model)."""
        return self._sim
