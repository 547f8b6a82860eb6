"""armlab.Model against `armlab model --json` and `armlab ik --json`."""

import warnings

import numpy as np
import pytest

import armlab

# Both sides run the same f64 code; 1e-12 leaves room only for the last bits of a JSON round
# trip (serde_json prints shortest round-trip decimals, so this is normally exact).
TOL = 1e-12

ROBOTS = [
    ("urdf/planar2.urdf", [0.3, -0.7], [0.4, -1.1], [0.2, 0.9]),
    ("urdf/scara3.urdf", [0.4, -0.9, 0.05], [0.3, 0.6, -0.1], [1.0, -0.5, 0.2]),
    ("urdf/rpr3.urdf", [0.2, 0.3, 0.5], [0.5, -0.4, 0.3], [0.1, 0.2, -0.3]),
    ("urdf/pendulum1.urdf", [0.8], [-1.2], [0.5]),
]


def csv(v):
    return ",".join(repr(float(x)) for x in v)


@pytest.mark.parametrize("kind", ["generic", "closed_form"])
@pytest.mark.parametrize("urdf,q,qd,qdd", ROBOTS)
def test_model_equals_the_cli(cli, urdf, q, qd, qdd, kind):
    want = cli.json("model", urdf, "--q", csv(q), "--qd", csv(qd), "--qdd", csv(qdd), "--model", kind)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m = armlab.Model(urdf, model=kind)
    assert m.dof == want["dof"] and m.joints == want["joints"] and m.ee_link == want["ee_link"]
    assert m.kind == want["model"]
    np.testing.assert_allclose(m.mass_matrix(q), want["M"], rtol=0, atol=TOL)
    np.testing.assert_allclose(m.coriolis(q, qd), want["c"], rtol=0, atol=TOL)
    np.testing.assert_allclose(m.gravity(q), want["g"], rtol=0, atol=TOL)
    np.testing.assert_allclose(m.rnea(q, qd, qdd), want["tau"], rtol=0, atol=TOL)
    np.testing.assert_allclose(m.jacobian(q), want["jacobian"], rtol=0, atol=TOL)
    pose = m.fk(q)
    np.testing.assert_allclose(pose[:3, 3], want["ee"]["position"], rtol=0, atol=TOL)
    np.testing.assert_allclose(pose[:3, :3], want["ee"]["rotation"], rtol=0, atol=TOL)
    np.testing.assert_array_equal(pose[3], [0, 0, 0, 1])
    # c = C q̇: the matrix and the vector agree (both are the model's own, two code paths).
    np.testing.assert_allclose(m.coriolis_matrix(q, qd) @ np.array(qd), want["c"], rtol=0, atol=1e-10)
    assert m.report(q, qd, qdd) == want


@pytest.mark.parametrize(
    "urdf,x",
    [
        ("urdf/planar2.urdf", [1.2, 0.0, 0.9]),
        ("urdf/scara3.urdf", [0.6, 0.3, 0.4]),
        ("urdf/rpr3.urdf", [0.3, 0.4, 1.1]),
    ],
)
def test_ik_returns_every_branch_of_the_cli(cli, urdf, x):
    want = cli.json("ik", urdf, "--x", csv(x))
    got = armlab.Model(urdf).ik(x)
    assert len(got) == len(want["solutions"]) >= 1
    for q, w in zip(got, want["solutions"]):
        np.testing.assert_allclose(q, w, rtol=0, atol=TOL)


def test_arrays_are_plain_writable_float64():
    m = armlab.Model("urdf/planar2.urdf")
    M = m.mass_matrix(np.array([0.1, 0.2]))
    assert M.dtype == np.float64 and M.shape == (2, 2) and M.flags.writeable
    M[0, 0] = 0.0  # the caller's copy
    assert m.mass_matrix([0.1, 0.2])[0, 0] != 0.0
