"""armlab.Model's analytic derivatives against Pinocchio's computeRNEADerivatives and
computeABADerivatives (skipped without the venv's `pin`), to 1e-10 in the max norm relative to
the reference's (zero entries make per-entry ratios meaningless). Pinocchio's dynamics carry no
joint friction: armlab's F_v q̇ is taken out of τ before comparing."""

import warnings

import numpy as np
import pytest

import armlab

pin = pytest.importorskip("pinocchio", reason="Pinocchio (pin) is not installed in this venv")

ROBOTS = ["planar2", "scara3", "rpr3", "ur5", "panda"]


def rel(a, b):
    return np.abs(a - b).max() / max(np.abs(b).max(), 1e-300)


@pytest.mark.parametrize("name", ROBOTS)
def test_derivatives_equal_pinocchio(name):
    urdf = f"urdf/{name}.urdf"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = armlab.Model(urdf)
    pm = pin.buildModelFromUrdf(urdf)
    if pm.nq != pm.nv or pm.nv != m.dof:
        pytest.skip(f"{name}: Pinocchio's configuration space differs (nq {pm.nq}, nv {pm.nv})")
    pm.gravity.linear = np.array([0.0, 0.0, -9.81])
    pd = pm.createData()
    fv = np.array(m.report([0.0] * m.dof)["friction"])
    rng = np.random.default_rng(23)
    lo = np.maximum(pm.lowerPositionLimit, -np.pi)
    hi = np.minimum(pm.upperPositionLimit, np.pi)
    for _ in range(100):
        q = rng.uniform(lo, hi)
        qd = rng.uniform(-2, 2, m.dof)
        qdd = rng.uniform(-3, 3, m.dof)
        tau = rng.uniform(-5, 5, m.dof)
        dq, dqd = m.rnea_derivatives(q, qd, qdd)
        rq, rv, _ = pin.computeRNEADerivatives(pm, pd, q, qd, qdd)
        assert rel(dq, rq) < 1e-10, name
        assert rel(dqd, rv + np.diag(fv)) < 1e-10, name
        fq, fqd, ftau = m.forward_dynamics_derivatives(q, qd, tau)
        aq, av, ainv = pin.computeABADerivatives(pm, pd, q, qd, tau - fv * qd)
        ainv = np.array(ainv)
        ainv = np.triu(ainv) + np.triu(ainv, 1).T
        assert rel(ftau, ainv) < 1e-10, name
        assert rel(fq, np.array(aq)) < 1e-10, name
        assert rel(fqd, np.array(av) - ainv @ np.diag(fv)) < 1e-10, name
