"""armlab.Model's analytic dynamics derivatives against `armlab model --derivatives --json` and
central differences of Model.rnea (step 1e-6: rounding about 2e-10 |τ|, truncation about 1e-13)."""

import warnings

import numpy as np
import pytest

import armlab

ROBOTS = [
    ("urdf/planar2.urdf", [0.3, -0.7], [0.4, -1.1], [0.2, 0.9], [1.0, -0.5]),
    ("urdf/rpr3.urdf", [0.2, 0.3, 0.5], [0.5, -0.4, 0.3], [0.1, 0.2, -0.3], [0.3, 2.0, -0.1]),
    ("urdf/pendulum1.urdf", [0.8], [-1.2], [0.5], [0.7]),
    ("urdf/ur5.urdf", [0.1, -1.2, 1.5, -0.3, 1.6, 0.2], [0.5] * 6, [-0.2] * 6, [1.0] * 6),
]


def csv(v):
    return ",".join(repr(float(x)) for x in v)


def load(urdf):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return armlab.Model(urdf)


@pytest.mark.parametrize("urdf,q,qd,qdd,tau", ROBOTS)
def test_derivatives_equal_the_cli_and_central_differences(cli, urdf, q, qd, qdd, tau):
    want = cli.json(
        "model", urdf, "--q", csv(q), "--qd", csv(qd), "--qdd", csv(qdd), "--tau", csv(tau),
        "--derivatives",
    )
    m = load(urdf)
    dq, dqd = m.rnea_derivatives(q, qd, qdd)
    fq, fqd, ftau = m.forward_dynamics_derivatives(q, qd, tau)
    for got, key in [(dq, "drnea_dq"), (dqd, "drnea_dqd"), (fq, "dfd_dq"), (fqd, "dfd_dqd"),
                     (ftau, "dfd_dtau")]:
        assert got.shape == (m.dof, m.dof)
        np.testing.assert_allclose(got, want[key], rtol=0, atol=1e-12)
    h = 1e-6
    for x, got, name in [(q, dq, "q"), (qd, dqd, "qd")]:
        ref = np.zeros_like(got)
        for j in range(m.dof):
            xp, xm = np.array(x, float), np.array(x, float)
            xp[j] += h
            xm[j] -= h
            args_p = {"q": q, "qd": qd, name: xp}
            args_m = {"q": q, "qd": qd, name: xm}
            ref[:, j] = (m.rnea(args_p["q"], args_p["qd"], qdd) - m.rnea(args_m["q"], args_m["qd"], qdd)) / (2 * h)
        assert np.abs(got - ref).max() <= 1e-6 * max(1.0, np.abs(ref).max()), name
    np.testing.assert_allclose(ftau @ m.mass_matrix(q), np.eye(m.dof), rtol=0, atol=1e-10)


def test_derivatives_reject_wrong_lengths_and_non_finite_values():
    m = load("urdf/planar2.urdf")
    with pytest.raises(armlab.InputError, match="--qdd"):
        m.rnea_derivatives([0.0, 0.0], [0.0, 0.0], [0.0])
    with pytest.raises(armlab.InputError, match="finite"):
        m.forward_dynamics_derivatives([0.0, 0.0], [0.0, 0.0], [0.0, float("nan")])
