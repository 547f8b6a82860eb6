"""armlab.Simulation: a scene stepped from Python. A Python reimplementation of a built-in law,
stepped through it, writes the built-in law's CSV; the scene's own law as a callable does too."""

import csv
import math

import numpy as np
import pytest

import armlab


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return header, np.array([[float(c) for c in r] for r in body])


def assert_close_columns(ours, theirs, rel, abs_):
    h1, a = ours
    h2, b = theirs
    assert h1 == h2
    assert a.shape == b.shape
    for j, name in enumerate(h1):
        x, y = a[:, j], b[:, j]
        both_nan = np.isnan(x) & np.isnan(y)
        ok = both_nan | (np.abs(x - y) <= np.maximum(abs_, rel * np.abs(y)))
        assert ok.all(), (name, np.flatnonzero(~ok)[:5], x[~ok][:3], y[~ok][:3])


def compliance(kp, kd):
    """The built-in `compliance` law (docs/interaction_control.md, the os_pd_gravity law):
    tau = g(q) + J^T (K_P (x_d - x) - K_D J qd), position task, world frame."""
    kp, kd = np.asarray(kp, float), np.asarray(kd, float)

    def law(obs, model):
        jac = model.jacobian()[:3]
        force = kp * (obs.ref.pos - obs.ee_pos) - kd * (jac @ obs.qd)
        return model.gravity() + jac.T @ force

    return law


def pd_gravity(kp, kd):
    """The built-in joint `pd` with gravity = "model": tau = K_P e + K_D e_dot + g(q)."""

    def law(obs, model):
        return kp * (obs.ref.pos - obs.q) + kd * (obs.ref.vel - obs.qd) + model.gravity()

    return law


def drive(sim, law):
    obs = sim.reset()
    steps = 0
    while not obs.done:
        obs = sim.step(law(obs, sim.model))
        steps += 1
    return obs, steps


LAWS = [
    ("scenes/scara3_compliance_equal.toml", compliance([100.0] * 3, [20.0, 20.0, 10.0])),
    ("scenes/scara3_pd_gravity.toml", pd_gravity(50.0, 5.0)),
]


@pytest.mark.parametrize("scene,law", LAWS)
def test_python_law_gives_the_builtin_csv_on_the_analytic_plant(tmp_path, scene, law):
    theirs = tmp_path / "builtin.csv"
    armlab.run(scene, plant="analytic").to_csv(theirs)
    ours = tmp_path / "python.csv"
    with armlab.Simulation(scene, plant="analytic", csv=ours) as sim:
        _, steps = drive(sim, law)
        assert steps == sim.steps
    assert_close_columns(read_csv(ours), read_csv(theirs), rel=1e-9, abs_=1e-12)


@pytest.mark.parametrize("scene,law", LAWS)
def test_python_law_ends_where_the_builtin_does_on_rapier(scene, law):
    builtin = armlab.run(scene, plant="rapier")
    with armlab.Simulation(scene, plant="rapier") as sim:
        obs, _ = drive(sim, law)
        summary = sim.close()
    assert summary["status"] == "completed"
    np.testing.assert_allclose(obs.ee_pos, builtin.ee[-1], rtol=1e-6)
    if np.abs(builtin.force[-1]).max() > 0:
        np.testing.assert_allclose(obs.force, builtin.force[-1], rtol=1e-6, atol=1e-9)
    else:
        np.testing.assert_array_equal(obs.force, builtin.force[-1])


@pytest.mark.parametrize(
    "scene,plant",
    [
        ("scenes/planar2_hold.toml", "analytic"),
        ("scenes/scara3_compliance_equal.toml", "analytic"),
        ("scenes/scara3_wall_contact.toml", "rapier"),
    ],
)
def test_the_builtin_callable_is_the_scene_law(tmp_path, scene, plant):
    sets = {"plant.duration": 0.5}
    theirs = armlab.run(scene, plant=plant, set=sets)
    path = tmp_path / "sim.csv"
    with armlab.Simulation(scene, plant=plant, set=sets, csv=path) as sim:
        law = sim.builtin()
        obs = sim.reset()
        while not obs.done:
            obs = sim.step(law(obs))
        summary = sim.close()
    ours = read_csv(path)
    h, b = read_csv_text(theirs.to_csv())
    # The built-in law's own signals are columns of the CLI run only.
    cols = [h.index(name) for name in ours[0]]
    np.testing.assert_array_equal(ours[1], b[:, cols])
    assert summary["status"] == theirs.summary["status"]


def read_csv_text(text):
    rows = list(csv.reader(text.splitlines()))
    return rows[0], np.array([[float(c) for c in r] for r in rows[1:]])


def test_observation_is_row_k_of_the_csv(tmp_path):
    path = tmp_path / "hold.csv"
    seen = []
    with armlab.Simulation("scenes/planar2_hold.toml", plant="analytic",
                           set={"plant.duration": 0.01}, csv=path) as sim:
        assert sim.dof == 2 and sim.dt == 0.001 and sim.steps == 10
        obs = sim.reset()
        tau = np.array([1.0, -0.5])
        while True:
            seen.append((obs.t, obs.q.copy(), obs.qd.copy(), obs.ee_pos.copy(), obs.force.copy()))
            if obs.done:
                break
            obs = sim.step(tau)
        assert obs.ee_rot.shape == (3, 3) and obs.ee_vel.shape == (6,)
        np.testing.assert_allclose(obs.ee_rot @ obs.ee_rot.T, np.eye(3), atol=1e-12)
        assert obs.ref.pos.shape == (2,) and obs.ref.rotation is None
        assert obs.object_forces.shape == (0, 3)
    header, table = read_csv(path)
    assert len(seen) == len(table) == 11
    for k, (t, q, qd, ee, f) in enumerate(seen):
        row = dict(zip(header, table[k]))
        assert t == row["t"] == k * 0.001 or math.isclose(t, row["t"])
        assert list(q) == [row["q0"], row["q1"]]
        assert list(qd) == [row["qd0"], row["qd1"]]
        assert list(ee) == [row["ee_x"], row["ee_y"], row["ee_z"]]
        assert list(f) == [row["f_x"], row["f_y"], row["f_z"]]
        if k < 10:
            assert [row["tau0"], row["tau1"]] == [1.0, -0.5]


def test_model_is_the_internal_model_at_the_current_state():
    arm = armlab.Model("urdf/scara3.urdf")
    with armlab.Simulation("scenes/scara3_compliance_equal.toml", plant="analytic") as sim:
        obs = sim.reset()
        for _ in range(5):
            obs = sim.step(np.array([0.1, -0.2, 0.0]))
        q, qd = obs.q.copy(), obs.qd.copy()
        m = sim.model
        np.testing.assert_allclose(m.mass_matrix(), arm.mass_matrix(q), rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(m.gravity(), arm.gravity(q), rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(m.coriolis(), arm.coriolis(q, qd), rtol=1e-9, atol=1e-14)
        jac = m.jacobian()
        assert jac.shape == (6, 3)
        # scara3 stands at the world origin unrotated: world and base Jacobians agree.
        np.testing.assert_allclose(jac, arm.jacobian(q), rtol=1e-12, atol=1e-14)
        # The world tool velocity is J q̇.
        np.testing.assert_allclose(obs.ee_vel, jac @ qd, rtol=1e-9, atol=1e-12)
        lam = m.task_inertia()
        jp = jac[:3]
        np.testing.assert_allclose(
            lam, np.linalg.inv(jp @ np.linalg.inv(m.mass_matrix()) @ jp.T), rtol=1e-8
        )


def test_a_scaled_internal_model_is_what_model_shows():
    sets = {"controller.model.mass_scale": 1.5}
    arm = armlab.Model("urdf/scara3.urdf")
    with armlab.Simulation("scenes/scara3_pd_gravity.toml", plant="analytic", set=sets) as sim:
        obs = sim.reset()
        np.testing.assert_allclose(sim.model.gravity(), 1.5 * arm.gravity(obs.q), rtol=1e-12,
                                   atol=1e-14)


def test_bad_torques_raise_and_record_nothing(tmp_path):
    path = tmp_path / "bad.csv"
    with armlab.Simulation("scenes/planar2_hold.toml", plant="analytic",
                           set={"plant.duration": 0.003}, csv=path) as sim:
        with pytest.raises(armlab.InputError):
            sim.step([0.0, 0.0])  # before reset
        obs = sim.reset()
        for bad in ([1.0], [1.0, 2.0, 3.0], [[1.0, 2.0]], [float("nan"), 0.0],
                    [0.0, float("inf")], np.array([1 + 2j, 0]), "ab", None):
            with pytest.raises(armlab.InputError):
                sim.step(bad)
        assert sim.observation().t == obs.t == 0.0
        while not obs.done:
            obs = sim.step([0.0, 0.0])  # a list works too
        with pytest.raises(armlab.InputError):
            sim.step([0.0, 0.0])
        summary = sim.close()
    assert summary["status"] == "completed"
    _, table = read_csv(path)
    assert len(table) == 4
    with pytest.raises(armlab.InputError):
        sim.step([0.0, 0.0])


def test_reset_restarts_from_q0_or_a_given_state():
    with armlab.Simulation("scenes/planar2_hold.toml", plant="analytic") as sim:
        first = sim.reset()
        q0 = first.q.copy()
        for _ in range(3):
            sim.step([1.0, 1.0])
        again = sim.reset()
        assert again.t == 0.0
        np.testing.assert_array_equal(again.q, q0)
        there = sim.reset(q0=[0.1, 0.2], qd0=[0.0, -1.0])
        np.testing.assert_array_equal(there.q, [0.1, 0.2])
        np.testing.assert_array_equal(there.qd, [0.0, -1.0])
        with pytest.raises(armlab.InputError):
            sim.reset(q0=[0.1])
        with pytest.raises(armlab.InputError):
            sim.reset(q0=[0.1, float("nan")])


def test_observation_arrays_are_overwritten_by_the_next_step():
    with armlab.Simulation("scenes/planar2_hold.toml", plant="analytic") as sim:
        obs = sim.reset()
        kept = obs.q.copy()
        view = obs.q
        nxt = sim.step([5.0, 5.0])
        nxt = sim.step([5.0, 5.0])
        assert view is nxt.q
        assert not np.array_equal(view, kept)
        assert obs.t == 0.0 and nxt.t == pytest.approx(0.002)
        with pytest.raises(ValueError):
            obs.q[0] = 1.0  # read-only: write to a copy


def test_cartesian_reference_and_object_forces():
    with armlab.Simulation("scenes/scara3_compliance_equal.toml", plant="analytic") as sim:
        obs = sim.reset()
        np.testing.assert_array_equal(obs.ref.pos, [0.645, 0.373, 0.2])
        np.testing.assert_array_equal(obs.ref.vel, np.zeros(3))
        assert obs.object_forces.shape == (1, 3)
        law = compliance([100.0] * 3, [20.0, 20.0, 10.0])
        while not obs.done:
            obs = sim.step(law(obs, sim.model))
        # At rest on the plate: f = K (z_r - z) = 2.5 N upwards, from the one object.
        assert obs.force[2] == pytest.approx(2.5, rel=1e-3)
        np.testing.assert_array_equal(obs.object_forces[0], obs.force)
        np.testing.assert_array_equal(obs.true.q, obs.q)


def test_bad_arguments():
    with pytest.raises(armlab.InputError):
        armlab.Simulation("scenes/no_such.toml")
    with pytest.raises(armlab.InputError):
        armlab.Simulation("scenes/planar2_hold.toml", plant="mujoco")
    with pytest.raises(armlab.InputError):
        armlab.Simulation("scenes/planar2_hold.toml", set={"controller.kpp": 1.0})
    for kwargs in ({"csv": "."}, {"rrd": "no_such_folder/x.rrd"}, {"csv": "a.x", "rrd": "a.x"}):
        with pytest.raises(armlab.InputError):
            armlab.Simulation("scenes/planar2_hold.toml", **kwargs)
    with pytest.raises(armlab.InputError):
        armlab.Simulation("scenes/planar2_hold.toml", signals=["q0"])  # a column of the run


def test_the_builtin_callable_maps_a_cartesian_reference_as_the_scene_does():
    # planar2_line's computed_torque takes its Cartesian line through the IK: obs.ref is the
    # Cartesian reference, the law gets the joint one, and the run is the CLI's.
    builtin = armlab.run("scenes/planar2_line.toml", plant="analytic")
    with armlab.Simulation("scenes/planar2_line.toml", plant="analytic") as sim:
        assert sim.reference_space == "cartesian"
        law = sim.builtin()
        obs = sim.reset()
        assert obs.ref.pos.shape == (3,)
        taus = []
        while not obs.done:
            taus.append(law(obs))
            obs = sim.step(taus[-1])
    np.testing.assert_array_equal(np.array(taus), builtin.tau[:-1])
    np.testing.assert_array_equal(obs.q, builtin.q[-1])


def test_with_sensor_models_true_is_the_plants_state():
    # A bias of 0.01 rad on the sensed q: what the law sees is off by it, .true is not.
    sets = {"sensors.q.bias": 0.01}
    with armlab.Simulation("scenes/planar2_hold.toml", plant="analytic", set=sets) as sim:
        obs = sim.reset()
        np.testing.assert_allclose(obs.q - obs.true.q, [0.01, 0.01], rtol=0, atol=1e-15)
        np.testing.assert_array_equal(obs.true.qd, obs.qd)
        for _ in range(5):
            obs = sim.step(np.zeros(2))
        np.testing.assert_allclose(obs.q - obs.true.q, [0.01, 0.01], rtol=0, atol=1e-12)
        assert obs.true.t == obs.t and obs.true.done == obs.done
    vec = armlab.VectorSimulation("scenes/planar2_hold.toml", 2, plant="analytic", set=sets)
    vobs = vec.reset()
    with pytest.raises(armlab.ArmlabError, match="true state"):
        vobs.true
    vec.close()
    vec = armlab.VectorSimulation("scenes/planar2_hold.toml", 2, plant="analytic")
    vobs = vec.reset()
    np.testing.assert_array_equal(vobs.true.q, vobs.q)
    vec.close()
