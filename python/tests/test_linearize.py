"""armlab.linearize against `armlab linearize --json`, and its errors."""

import math

import pytest

import armlab


def test_linearize_equals_the_cli_json(cli):
    scene = "scenes/scara3_force_sampled.toml"
    sets = {"controller.kf": 0.05}
    lin = armlab.linearize(scene, set=sets)
    assert lin == cli.json("linearize", scene, "--set", "controller.kf=0.05")
    assert lin["stable"] is True
    assert lin["continuous"] is None  # the delayed force makes the loop sampled-only
    assert "f_z@k-1" in lin["state_names"]
    magnitudes = [math.hypot(re, im) for re, im in lin["eigenvalues"]]
    assert max(magnitudes) == pytest.approx(lin["margin"], rel=1e-15)
    assert lin["margin"] < 1.0


def test_a_run_state_and_the_continuous_loop(cli):
    scene = "scenes/scara3_compliance_equal.toml"
    lin = armlab.linearize(scene, t=0.5)
    assert lin == cli.json("linearize", scene, "--t", "0.5")
    assert lin["operating_point"]["kind"] == "time"
    c = lin["continuous"]
    assert c["stable"] is True
    assert len(c["eigenvalues"]) == len(c["damping_ratios"]) == len(c["natural_frequencies"]) == 6


def test_no_equilibrium_is_an_input_error_with_the_cli_line(cli):
    scene = "scenes/scara3_os_pd_sine.toml"
    with pytest.raises(armlab.InputError) as e:
        armlab.linearize(scene)
    assert str(e.value) == cli.error("linearize", scene)
    assert e.value.key == "reference"
    assert "no equilibrium" in e.value.expected
    with pytest.raises(armlab.InputError):
        armlab.linearize(scene, at="somewhere")
