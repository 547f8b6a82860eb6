"""armlab.sweep against `armlab sweep --csv`; shards merged; the Ray sweep."""

import pytest

import armlab
from armlab import _armlab

SCENE = "scenes/planar2_hold.toml"
# Seed 000's comparison, with failing runs first so that rows carry different columns. The
# closed form is asked for explicitly, so a tilted base is a run failure (a row); an unknown law
# would refuse the whole sweep before any run (docs/design.md, "Hostile input").
VARY = {
    "robot.base_rpy": [[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]],
    "controller.kind": ["inertia_pd", "computed_torque", "adaptive_mass"],
    "controller.model.mass_scale": [1.1, 1.3],
}
SET = {"controller.model.kind": "closed_form"}
SET_ARGS = ["--set", "controller.model.kind=closed_form"]


def cli_vary():
    out = []
    for spec in armlab._vary_args(VARY):
        out += ["--vary", spec]
    return out


def test_sweep_equals_the_cli_csv(cli, tmp_path):
    path = tmp_path / "all.csv"
    out = cli("sweep", SCENE, "--plant", "analytic", "--jobs", "2", *cli_vary(), *SET_ARGS, "--csv", path, check=False)
    assert out.returncode == 1  # the tilted-base rows fail
    rows = armlab.sweep(SCENE, VARY, jobs=2, plant="analytic", set=SET)
    assert rows.csv == path.read_text()
    assert len(rows) == 12 and [r["index"] for r in rows] == list(range(12))
    assert rows[0]["status"] == "error" and rows[0]["error"]
    assert rows[11]["controller.kind"] == "adaptive_mass" and rows[11]["m_hat.link1"] > 0
    assert rows[8]["error"] is None and isinstance(rows[8]["steady_state_error.joint1"], float)
    # inertia_pd and computed_torque on the tilted base; adaptive_mass estimates its own model.
    assert rows.failures() == 4
    # Threads do not change the rows.
    assert armlab.sweep(SCENE, VARY, jobs=1, plant="analytic", set=SET) == rows


def test_sharded_and_merged_equals_unsharded(cli, tmp_path):
    whole = armlab.sweep(SCENE, VARY, jobs=2, plant="analytic", set=SET).csv
    specs = armlab._vary_args(VARY)
    for n in (3, 8, 11):
        parts = [
            (f"part-{k}", *_armlab.sweep_csv(SCENE, specs, 1, "analytic", ["controller.model.kind=closed_form"], (k, n)))
            for k in range(n)
        ]
        assert _armlab.merge_csv(parts[::-1]) == whole
    # The command line's files, merged by the command line.
    names = []
    for k in range(3):
        part = tmp_path / f"part-{k}.csv"
        cli("sweep", SCENE, "--plant", "analytic", *cli_vary(), *SET_ARGS, "--shard", f"{k}/3", "--csv", part, check=False)
        names.append(part)
    cli("sweep", "--merge", *names, "--csv", tmp_path / "merged.csv")
    assert (tmp_path / "merged.csv").read_text() == whole


def test_ray_sweep_equals_the_local_sweep():
    ray = pytest.importorskip("ray", reason="the [ray] extra is not installed")
    import armlab.ray as armlab_ray

    local = armlab.sweep(SCENE, VARY, jobs=2, plant="analytic", set=SET)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        distributed = armlab_ray.sweep(SCENE, VARY, plant="analytic", set=SET)
        with pytest.raises(armlab.InputError) as bad:
            armlab_ray.sweep("scenes/no_such_scene.toml", VARY)
    finally:
        ray.shutdown()
    assert distributed == local
    assert distributed.rows == local.rows
    assert "no_such_scene.toml" in str(bad.value)


def test_ctrl_c_interrupts_a_sweep_within_a_tenth_of_a_second():
    import os
    import signal
    import threading
    import time

    vary = {"controller.model.mass_scale": [1.0, 1.1, 1.2, 1.3]}
    sets = {"plant.duration": 100.0}  # each combination far longer than the test
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        armlab.sweep(SCENE, vary, jobs=2, plant="rapier", set=sets)
    elapsed = time.perf_counter() - start
    timer.join()
    assert elapsed < 0.5 + 0.1 + 0.05, elapsed
