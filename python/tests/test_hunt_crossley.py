"""The Hunt–Crossley impact reference (hunt_crossley.py) against its closed-form limits."""

import math

import pytest
from hunt_crossley import impact, rebound_velocity


def test_an_undamped_impact_is_elastic():
    # d = 0: a linear spring gives the speed back, after half a period π √(m/k), at depth
    # v_in / ω.
    for m, k, v in ((0.2, 1e5, 0.626), (1.0, 1e7, 2.0), (5.0, 300.0, 0.01)):
        v_out, t_c, depth = impact(m, k, 0.0, v)
        omega = math.sqrt(k / m)
        assert abs(v_out - v) <= 1e-8 * v, (m, k, v, v_out)
        assert abs(t_c - math.pi / omega) <= 1e-8 * t_c
        assert abs(depth - v / omega) <= 1e-6 * depth


def test_the_rebound_depends_on_d_times_v_alone():
    # Without gravity the impact scales out of m and k: only d · v_in is left.
    base = rebound_velocity(0.2, 1e5, 0.5, 0.626) / 0.626
    for m, k in ((1.0, 1e5), (0.2, 1e7), (3.0, 42.0)):
        assert abs(rebound_velocity(m, k, 0.5, 0.626) / 0.626 - base) <= 1e-8
    assert abs(rebound_velocity(0.2, 1e5, 0.25, 1.252) / 1.252 - base) <= 1e-8


def test_small_damping_restitution_is_one_minus_two_thirds_d_v():
    # e = 1 − (2/3) d v + O((d v)²): the first-order slope, and a remainder that shrinks as
    # (d v)² (measured: 0.44 (d v)², the second-order term of the expansion).
    remainders = []
    for dv in (1e-2, 1e-3, 1e-4):
        v = 0.5
        e = rebound_velocity(0.2, 1e5, dv / v, v) / v
        remainders.append(abs(e - (1.0 - 2.0 / 3.0 * dv)))
        assert abs((1.0 - e) / dv - 2.0 / 3.0) < dv, (dv, e)
        assert remainders[-1] < 0.5 * dv * dv, (dv, e)
    # Quadratic: each tenfold smaller d v leaves a remainder about a hundred times smaller
    # (down to the solver's 1e-10 floor).
    assert remainders[1] < remainders[0] / 50.0
    assert remainders[2] < max(remainders[1] / 50.0, 1e-9)


def test_damping_always_takes_energy_and_gravity_slows_the_exit():
    v = 0.626
    e = [rebound_velocity(0.2, 1e5, d, v) / v for d in (0.0, 0.1, 1.0, 10.0)]
    assert all(a > b for a, b in zip(e, e[1:])), e
    assert 0.0 < e[-1] < 1.0
    # Gravity pushing into the surface makes the exit slower than without it.
    assert rebound_velocity(0.2, 1e5, 0.1, v, g=9.81) < rebound_velocity(0.2, 1e5, 0.1, v)


def test_bad_input_is_refused():
    with pytest.raises(ValueError):
        impact(0.0, 1e5, 0.0, 1.0)
    with pytest.raises(ValueError):
        impact(1.0, 1e5, -1.0, 1.0)
    with pytest.raises(ValueError):
        impact(1.0, float("nan"), 0.0, 1.0)
