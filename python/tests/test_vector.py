"""armlab.run(scene, controller=fn) and armlab.VectorSimulation against Simulation."""

import numpy as np
import pytest

import armlab


def pd(obs, model):
    return 50.0 * (obs.ref.pos - obs.q) + 5.0 * (obs.ref.vel - obs.qd) + model.gravity()


def test_run_with_a_callable_is_the_simulation_loop(tmp_path):
    scene = "scenes/scara3_pd_gravity.toml"
    sets = {"plant.duration": 0.2}
    r = armlab.run(scene, plant="analytic", set=sets, controller=pd)
    assert isinstance(r, armlab.RunResult)
    path = tmp_path / "sim.csv"
    with armlab.Simulation(scene, plant="analytic", set=sets, csv=path) as sim:
        obs = sim.reset()
        while not obs.done:
            obs = sim.step(pd(obs, sim.model))
        summary = sim.close()
    assert r.to_csv() == path.read_text()
    assert r.summary == summary
    # The built-in law is the same arithmetic: the same run.
    builtin = armlab.run(scene, plant="analytic", set=sets)
    np.testing.assert_array_equal(r.q, builtin.q)
    np.testing.assert_array_equal(r.tau, builtin.tau)


def test_run_with_signals_records_them_as_columns():
    calls = []

    def law(obs, model):
        calls.append(obs.t)
        e = obs.ref.pos - obs.q
        return pd(obs, model), {"err0": e[0], "t_seen": obs.t}

    r = armlab.run("scenes/scara3_pd_gravity.toml", plant="analytic",
                   set={"plant.duration": 0.05}, controller=law)
    assert sorted(r.extras) == ["err0", "t_seen"]
    np.testing.assert_array_equal(r.extras["t_seen"][:-1], r.t[:-1])
    np.testing.assert_allclose(r.extras["err0"][:-1], (r.q_ref - r.q)[:-1, 0], rtol=1e-15)
    # The law was called once per control period.
    assert len(calls) == len(r) - 1 == 50
    assert r.to_csv().splitlines()[0].endswith("err0,t_seen")


def test_run_with_a_bad_callable():
    with pytest.raises(armlab.InputError):
        armlab.run("scenes/scara3_pd_gravity.toml", plant="analytic",
                   controller=lambda obs, model: [1.0])
    with pytest.raises(armlab.InputError):
        armlab.run("scenes/scara3_pd_gravity.toml", plant="analytic",
                   controller=lambda obs, model: ([0.0] * 3, {"q0": 1.0}))
    with pytest.raises(ZeroDivisionError):
        armlab.run("scenes/scara3_pd_gravity.toml", plant="analytic",
                   controller=lambda obs, model: 1 / 0)


@pytest.mark.parametrize("plant", ["analytic", "rapier"])
def test_vector_simulation_equals_separate_simulations(plant):
    scene = "scenes/planar2_hold.toml"
    sets = [{"plant.duration": 0.05, "robot.q0": [0.1 * i, -0.2]} for i in range(4)]
    rng = np.random.default_rng(1)
    taus = rng.normal(size=(51, 4, 2)) * 5.0
    vec = armlab.VectorSimulation(scene, 4, plant=plant, set=sets)
    serial = [armlab.Simulation(scene, plant=plant, set=s) for s in sets]
    vobs = vec.reset()
    sobs = [s.reset() for s in serial]
    k = 0
    while True:
        assert vobs.t.shape == (4,) and vobs.q.shape == (4, 2) and vobs.ee_rot.shape == (4, 3, 3)
        for i, o in enumerate(sobs):
            for name in ("q", "qd", "ee_pos", "ee_rot", "ee_vel", "force", "object_forces"):
                np.testing.assert_array_equal(getattr(vobs, name)[i], getattr(o, name), name)
            np.testing.assert_array_equal(vobs.ref.pos[i], o.ref.pos)
            assert vobs.t[i] == o.t and vobs.done[i] == o.done
        if vobs.done.all():
            break
        vobs = vec.step(taus[k])
        sobs = [s.step(taus[k][i]) for i, s in enumerate(serial)]
        k += 1
    assert k == 50
    summaries = vec.close()
    assert [s["status"] for s in summaries] == ["completed"] * 4
    assert summaries == [s.close() for s in serial]
    assert vec.status == ["completed"] * 4


def test_a_world_that_stops_is_reported_and_the_others_go_on():
    sets = [{"plant.duration": 0.05}, {"plant.duration": 0.02}, {"plant.duration": 0.05}]
    vec = armlab.VectorSimulation("scenes/planar2_hold.toml", 3, plant="analytic", set=sets)
    obs = vec.reset()
    tau = np.zeros((3, 2))
    steps = 0
    while not obs.done.all():
        big = tau.copy()
        if steps == 5:
            big[2] = 1e300  # world 2 blows up
        obs = vec.step(big)
        steps += 1
        if steps == 21:
            assert list(obs.done) == [False, True, True]
    assert vec.status == ["completed", "completed", "stopped"]
    assert vec.reasons[0] is None and vec.reasons[2]
    assert steps == 50
    summaries = vec.close()
    assert summaries[2]["status"] == "stopped"


def test_vector_simulation_bad_input():
    vec = armlab.VectorSimulation("scenes/planar2_hold.toml", 2, plant="analytic")
    vec.reset()
    for bad in (np.zeros((3, 2)), np.zeros(2), np.full((2, 2), np.nan)):
        with pytest.raises(armlab.InputError):
            vec.step(bad)
    assert vec.observation().t.tolist() == [0.0, 0.0]
    with pytest.raises(armlab.InputError):
        armlab.VectorSimulation("scenes/planar2_hold.toml", 2, set=[{}])
    with pytest.raises(armlab.InputError):
        armlab.VectorSimulation("scenes/planar2_hold.toml", 0)


def test_another_thread_waits_for_a_step_without_deadlock():
    # A step runs with the GIL released while holding the simulation; another thread asking
    # for the status must wait without holding the GIL (else neither could go on). In a child
    # process so that a regression fails on its timeout instead of hanging the suite.
    import subprocess
    import sys

    code = """
import threading, numpy as np, armlab
vec = armlab.VectorSimulation("scenes/planar2_hold.toml", 8, plant="rapier",
                              set={"plant.duration": 0.5})
vec.reset()
def work():
    obs = vec.observation()
    while not obs.done.all():
        obs = vec.step(np.zeros((8, 2)))
t = threading.Thread(target=work)
t.start()
seen = 0
while t.is_alive():
    seen += len(vec.status)
t.join()
print(vec.status[0], seen > 0)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["completed", "True"]


def test_run_with_a_callable_writes_its_recording(tmp_path):
    rrd = tmp_path / "law.rrd"
    r = armlab.run("scenes/scara3_pd_gravity.toml", plant="analytic",
                   set={"plant.duration": 0.02}, rrd=rrd,
                   controller=lambda obs, model: (pd(obs, model), {"k": 1.0}))
    assert rrd.stat().st_size > 0
    assert len(r) == 21 and list(r.extras) == ["k"]
