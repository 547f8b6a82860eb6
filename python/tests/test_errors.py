"""Bad input raises armlab.InputError (a ValueError) with the command line's one-line message."""

import pytest

import armlab


def raised(f, *args, **kwargs):
    with pytest.raises(armlab.InputError) as e:
        f(*args, **kwargs)
    assert isinstance(e.value, ValueError) and isinstance(e.value, armlab.ArmlabError)
    return str(e.value)


def test_run_errors_match_the_cli(cli):
    cases = [
        (("run", "scenes/no_such_scene.toml"), ("scenes/no_such_scene.toml",), {}),
        (("run", "scenes/planar2_hold.toml", "--set", "controller.kpp=1"),
         ("scenes/planar2_hold.toml",), {"set": {"controller.kpp": 1}}),
        (("run", "scenes/planar2_hold.toml", "--set", "plant.dt=-1"),
         ("scenes/planar2_hold.toml",), {"set": {"plant.dt": -1}}),
        (("run", "urdf/planar2.urdf"), ("urdf/planar2.urdf",), {}),
    ]
    for args, pargs, kwargs in cases:
        assert raised(armlab.run, *pargs, **kwargs) == cli.error(*args), args


def test_model_errors_match_the_cli(cli):
    assert raised(armlab.Model, "urdf/no_such.urdf") == cli.error("model", "urdf/no_such.urdf", "--q", "0")
    assert raised(armlab.Model, "scenes/planar2_hold.toml") == cli.error(
        "model", "scenes/planar2_hold.toml", "--q", "0"
    )
    m = armlab.Model("urdf/planar2.urdf")
    assert raised(m.mass_matrix, [0.1, 0.2, 0.3]) == cli.error("model", "urdf/planar2.urdf", "--q", "0.1,0.2,0.3")
    assert raised(m.gravity, [0.1, float("nan")]) == cli.error("model", "urdf/planar2.urdf", "--q", "0.1,NaN")
    assert raised(m.ik, [9.0, 0.0, 0.0]) == cli.error("ik", "urdf/planar2.urdf", "--x", "9,0,0")
    assert raised(armlab.Model, "urdf/planar2.urdf", ee="nope") == cli.error(
        "model", "urdf/planar2.urdf", "--q", "0,0", "--ee", "nope"
    )


def test_sweep_errors_match_the_cli(cli):
    assert raised(armlab.sweep, "scenes/planar2_hold.toml", ["controller.kp"]) == cli.error(
        "sweep", "scenes/planar2_hold.toml", "--vary", "controller.kp"
    )
    assert raised(armlab.sweep, "scenes/no_such.toml", {"controller.kp": [1]}) == cli.error(
        "sweep", "scenes/no_such.toml", "--vary", "controller.kp=1"
    )


def test_other_bad_arguments():
    assert "expected rapier or analytic" in raised(armlab.run, "scenes/planar2_hold.toml", plant="mujoco")
    assert "expected closed_form or generic" in raised(armlab.Model, "urdf/planar2.urdf", model="exact")
    assert "cannot write" in raised(armlab.run, "scenes/planar2_hold.toml", set={"plant.dt": object()})


def test_values_become_the_cli_text():
    import numpy as np

    assert armlab._toml_value(np.float64(1.1)) == "1.1"
    assert armlab._toml_value(np.arange(3) * 0.5) == "[0.0, 0.5, 1.0]"
    assert armlab._toml_value([True, 2, "pd"]) == '[true, 2, "pd"]'
    assert armlab._vary_args({"a.b": np.array([1.1, 1.2])}) == ["a.b=1.1,1.2"]
    assert armlab._toml_value(float("-inf")) == "-inf"


def test_complex_and_overflowing_inputs_are_refused():
    import numpy as np

    m = armlab.Model("urdf/planar2.urdf")
    for q in (np.array([0.1 + 1j, 0.2]), [0.1, 2j], [np.complex128(0.3), 0.1]):
        assert "expected real numbers" in raised(m.gravity, q)
    # Integers and bools are real.
    m.gravity(np.array([0, 1]))
    assert "not finite" in raised(m.coriolis, [0.1, 0.2], [1e300, 1e300])


def test_bad_jobs_is_an_input_error():
    assert raised(armlab.sweep, "scenes/planar2_hold.toml", {"controller.kp": [1.0]}, jobs=-3) == (
        "--jobs: expected at least 1, got -3"
    )


def test_vary_lists_are_passed_as_lists(cli, tmp_path):
    # A value holding a comma is one value (the CLI needs TOML quotes for that).
    rows = armlab.sweep("scenes/planar2_hold.toml", {"description": ["a,b", "c"]},
                        plant="analytic", set={"plant.duration": 0.01})
    assert [r["description"] for r in rows] == ["a,b", "c"]
    path = tmp_path / "cli.csv"
    cli("sweep", "scenes/planar2_hold.toml", "--plant", "analytic", "--set", "plant.duration=0.01",
        "--vary", 'description="a,b",c', "--csv", path)
    assert len(path.read_text().splitlines()) == 3


def test_output_paths_are_checked_before_the_run(cli, tmp_path):
    assert raised(armlab.run, "scenes/planar2_hold.toml", rrd=".") == cli.error(
        "run", "scenes/planar2_hold.toml", "--rrd", "."
    )
    missing = tmp_path / "no" / "x.rrd"
    assert raised(armlab.run, "scenes/planar2_hold.toml", rrd=missing) == cli.error(
        "run", "scenes/planar2_hold.toml", "--rrd", missing
    )


def test_input_errors_carry_file_key_expected_and_got():
    with pytest.raises(armlab.InputError) as e:
        armlab.run("scenes/planar2_hold.toml", set={"plant.dt": -1})
    assert e.value.file == "scenes/planar2_hold.toml"
    assert e.value.key == "plant.dt"
    assert e.value.expected == "a number > 0"
    assert e.value.got == "-1"
    # The key path of a value inside an array, and of a sweep's combination.
    with pytest.raises(armlab.InputError) as e:
        armlab.run("scenes/planar2_hold.toml", set={"robot.q0": [1.0]})
    assert (e.value.key, e.value.expected, e.value.got) == ("robot.q0", "2 values (one per joint)", "1")
    with pytest.raises(armlab.InputError) as e:
        armlab.sweep("scenes/planar2_hold.toml", {"plant.dt": [0.001, -1]})
    assert (e.value.file, e.value.key) == ("scenes/planar2_hold.toml", "plant.dt")
    # An error with no key or file has None there, not an empty string.
    with pytest.raises(armlab.InputError) as e:
        armlab.run("scenes/no_such_scene.toml")
    assert e.value.key is None and e.value.got is None
