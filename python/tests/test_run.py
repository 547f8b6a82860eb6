"""armlab.run against `armlab run --csv/--json`, and the GIL released while it runs."""

import threading

import numpy as np
import pytest

import armlab


@pytest.mark.parametrize(
    "scene,plant,sets",
    [
        ("scenes/planar2_hold.toml", "analytic", {"controller.kind": "inertia_pd"}),
        ("scenes/scara3_wall_contact.toml", None, {}),
        ("scenes/scara3_force_pi.toml", None, {"plant.duration": 0.5}),
    ],
)
def test_run_equals_the_cli_csv_and_summary(cli, tmp_path, scene, plant, sets):
    path = tmp_path / "cli.csv"
    args = ["run", scene, "--csv", path]
    if plant:
        args += ["--plant", plant]
    for k, v in sets.items():
        args += ["--set", f"{k}={armlab._toml_value(v)}"]
    summary = cli.json(*args)
    r = armlab.run(scene, plant=plant, set=sets)
    assert r.to_csv() == path.read_text()
    assert r.summary == summary
    # The columns are the CSV's, in SI units.
    table = np.genfromtxt(path, delimiter=",", names=True)
    n = len(r.joints)
    assert r.q.shape == (len(table), n) and r.ee.shape == (len(table), 3)
    np.testing.assert_array_equal(r.t, table["t"])
    for i in range(n):
        np.testing.assert_array_equal(r.q[:, i], table[f"q{i}"])
        np.testing.assert_array_equal(r.qd[:, i], table[f"qd{i}"])
        np.testing.assert_array_equal(r.q_ref[:, i], table[f"qref{i}"])
        np.testing.assert_array_equal(r.tau[:, i], table[f"tau{i}"])
    for i, a in enumerate("xyz"):
        np.testing.assert_array_equal(r.ee[:, i], table[f"ee_{a}"])
        np.testing.assert_array_equal(r.force[:, i], table[f"f_{a}"])
    for name, values in r.extras.items():
        np.testing.assert_array_equal(values, table[name])
    # to_csv(path) writes the same file.
    r.to_csv(tmp_path / "py.csv")
    assert (tmp_path / "py.csv").read_text() == path.read_text()


def test_run_writes_a_recording(tmp_path):
    rrd = tmp_path / "run.rrd"
    armlab.run("scenes/planar2_hold.toml", plant="analytic", set={"plant.duration": 0.1}, rrd=rrd)
    assert rrd.stat().st_size > 0


def test_runs_release_the_gil():
    # While a run goes in a thread, this thread keeps executing Python: if the run held the
    # GIL it would not get past the first few iterations until the run returned.
    done = []
    worker = threading.Thread(
        target=lambda: done.append(armlab.run("scenes/planar2_hold.toml", plant="rapier"))
    )
    count = 0
    worker.start()
    while worker.is_alive():
        count += 1
    worker.join()
    assert done and done[0].summary["status"] == "completed"
    assert count > 1000, count


def test_ctrl_c_interrupts_a_run_within_a_tenth_of_a_second():
    # SIGINT arrives while the run goes with the GIL released: KeyboardInterrupt within 0.1 s
    # of it, not when the run would have ended.
    import os
    import signal
    import time

    sets = {"plant.duration": 200.0}  # seconds of rapier simulation: far longer than the test
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        armlab.run("scenes/planar2_hold.toml", plant="rapier", set=sets)
    elapsed = time.perf_counter() - start
    timer.join()
    assert elapsed < 0.3 + 0.1 + 0.05, elapsed  # + the 50 ms a loaded machine may add


def test_ctrl_c_closes_the_recording_as_the_cli_does(tmp_path):
    import os
    import signal

    rrd = tmp_path / "cut.rrd"
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        armlab.run("scenes/planar2_hold.toml", plant="rapier", set={"plant.duration": 200.0},
                   rrd=rrd)
    timer.join()
    # Closed with what was recorded until the interrupt, at its path.
    assert rrd.stat().st_size > 0
    assert [p.name for p in tmp_path.iterdir()] == ["cut.rrd"]
