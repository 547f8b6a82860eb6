"""The 1-D Hunt–Crossley impact, solved independently of armlab: the reference the analytic
plant's dropped cube is held to.

A body of mass m meets a surface at speed v_in. With x the penetration (x > 0 in contact) and
ẋ its rate, the surface pushes back with the Hunt–Crossley force of a linear spring,

    f = max(0, k x (1 + d ẋ)),        m ẍ = m g − f,

(k the contact stiffness in N/m, d the dissipation in s/m, g the gravity along the approach,
zero for the bare impact), from x = 0, ẋ = v_in until the body leaves the surface again
(x = 0 with ẋ < 0). The rebound velocity is −ẋ there. scipy's `solve_ivp` (DOP853) integrates it
at rtol 1e-10 with the exit located as an event.

Without gravity the rebound depends on d · v_in alone (x = (v_in/ω) ξ, t = τ/ω with ω² = k/m
turn the equation into ξ'' = −ξ (1 + d v_in ξ')); d = 0 is elastic, and for small d · v_in the
coefficient of restitution is e = 1 − (2/3) d v_in + O((d v_in)²) (the energy the damper takes
over the undamped half-cycle, (2/3) m d v_in³, out of ½ m v_in²).
"""

import math

import numpy as np
from scipy.integrate import solve_ivp

RTOL = 1e-10


def contact_force(k, d, x, xd):
    """The Hunt–Crossley force (N) at penetration x (m) and penetration rate xd (m/s)."""
    if x <= 0.0:
        return 0.0
    return max(0.0, k * x * (1.0 + d * xd))


def impact(m, k, d, v_in, g=0.0, rtol=RTOL):
    """The impact of a body of mass m (kg) arriving at v_in (m/s, > 0) on a surface of stiffness
    k (N/m) and dissipation d (s/m), with gravity g (m/s², along the approach).

    Returns (rebound velocity in m/s, contact time in s, deepest penetration in m). Raises
    ValueError for bad input and RuntimeError when the body does not leave the surface within
    a thousand undamped contact times (it came to rest on it).
    """
    for name, value in (("m", m), ("k", k), ("v_in", v_in)):
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"{name}: expected a finite number > 0, got {value}")
    for name, value in (("d", d), ("g", g)):
        if not (math.isfinite(value) and value >= 0.0):
            raise ValueError(f"{name}: expected a finite number >= 0, got {value}")
    omega = math.sqrt(k / m)

    def rhs(_t, y):
        x, xd = y
        return [xd, g - contact_force(k, d, x, xd) / m]

    def leaves(_t, y):
        return y[0]

    leaves.terminal = True
    leaves.direction = -1.0

    # The undamped half-cycle is π/ω; the event stops the integration at the exit.
    t_end = 1000.0 * math.pi / omega
    sol = solve_ivp(
        rhs,
        (0.0, t_end),
        [0.0, v_in],
        method="DOP853",
        rtol=rtol,
        atol=rtol * v_in / omega * 1e-3,
        events=leaves,
        dense_output=True,
        # A step of at most a tenth of the half-cycle: the start (x = 0, leaving at once is
        # not an exit, as ẋ > 0) and the whole contact are resolved.
        max_step=0.1 * math.pi / omega,
    )
    if sol.status != 1 or len(sol.t_events[0]) == 0:
        raise RuntimeError("the body did not leave the surface")
    t_exit = sol.t_events[0][0]
    xd_exit = sol.y_events[0][0][1]
    ts = np.linspace(0.0, t_exit, 2001)
    depth = float(np.max(sol.sol(ts)[0]))
    return -xd_exit, t_exit, depth


def rebound_velocity(m, k, d, v_in, g=0.0):
    """The rebound velocity (m/s) of [`impact`]."""
    return impact(m, k, d, v_in, g)[0]
