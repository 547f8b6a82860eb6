"""armlab.sweep against `armlab sweep --csv`; shards merged; the Ray sweep."""

import pytest

import armlab
from armlab import _armlab

SCENE = "scenes/planar2_hold.toml"
# Seed 000's comparison, with a failing law first so that rows carry different columns.
VARY = {
    "controller.kind": ["no_such_law", "inertia_pd", "computed_torque", "adaptive_mass"],
    "controller.model.mass_scale": [1.1, 1.3],
}


def cli_vary():
    out = []
    for spec in armlab._vary_args(VARY):
        out += ["--vary", spec]
    return out


def test_sweep_equals_the_cli_csv(cli, tmp_path):
    path = tmp_path / "all.csv"
    out = cli("sweep", SCENE, "--plant", "analytic", "--jobs", "2", *cli_vary(), "--csv", path, check=False)
    assert out.returncode == 1  # the no_such_law rows fail
    rows = armlab.sweep(SCENE, VARY, jobs=2, plant="analytic")
    assert rows.csv == path.read_text()
    assert len(rows) == 8 and [r["index"] for r in rows] == list(range(8))
    assert rows[0]["status"] == "error" and "no_such_law" in rows[0]["error"]
    assert rows[7]["controller.kind"] == "adaptive_mass" and rows[7]["m_hat.link1"] > 0
    assert rows[2]["error"] is None and isinstance(rows[2]["steady_state_error.joint1"], float)
    assert rows.failures() == 2
    # Threads do not change the rows.
    assert armlab.sweep(SCENE, VARY, jobs=1, plant="analytic") == rows


def test_sharded_and_merged_equals_unsharded(cli, tmp_path):
    whole = armlab.sweep(SCENE, VARY, jobs=2, plant="analytic").csv
    specs = armlab._vary_args(VARY)
    for n in (3, 8, 11):
        parts = [
            (f"part-{k}", *_armlab.sweep_csv(SCENE, specs, 1, "analytic", [], (k, n)))
            for k in range(n)
        ]
        assert _armlab.merge_csv(parts[::-1]) == whole
    # The command line's files, merged by the command line.
    names = []
    for k in range(3):
        part = tmp_path / f"part-{k}.csv"
        cli("sweep", SCENE, "--plant", "analytic", *cli_vary(), "--shard", f"{k}/3", "--csv", part, check=False)
        names.append(part)
    cli("sweep", "--merge", *names, "--csv", tmp_path / "merged.csv")
    assert (tmp_path / "merged.csv").read_text() == whole


def test_ray_sweep_equals_the_local_sweep():
    ray = pytest.importorskip("ray", reason="the [ray] extra is not installed")
    import armlab.ray as armlab_ray

    local = armlab.sweep(SCENE, VARY, jobs=2, plant="analytic")
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        distributed = armlab_ray.sweep(SCENE, VARY, plant="analytic")
        with pytest.raises(armlab.InputError) as bad:
            armlab_ray.sweep("scenes/no_such_scene.toml", VARY)
    finally:
        ray.shutdown()
    assert distributed == local
    assert distributed.rows == local.rows
    assert "no_such_scene.toml" in str(bad.value)
