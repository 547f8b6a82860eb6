"""armlab.gym.ArmlabEnv passes Gymnasium's own checker, on a joint-space and a contact scene."""

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402

import armlab  # noqa: E402
from armlab.gym import ArmlabEnv  # noqa: E402


@pytest.mark.parametrize("observation", ["dict", "flat"])
@pytest.mark.parametrize(
    "scene,plant",
    [("scenes/scara3_pd_gravity.toml", "analytic"), ("scenes/scara3_force_pi.toml", "rapier")],
)
def test_check_env_passes(scene, plant, observation):
    env = ArmlabEnv(scene, plant=plant, set={"plant.duration": 0.05}, observation=observation)
    check_env(env, skip_render_check=True)
    env.close()


def test_spaces_rewards_and_the_episode_end():
    env = ArmlabEnv("scenes/scara3_pd_gravity.toml", plant="analytic",
                    set={"plant.duration": 0.01})
    np.testing.assert_array_equal(env.action_space.high, [1000.0, 1000.0, 1000.0])
    obs, info = env.reset(seed=3)
    assert set(obs) == {"q", "qd", "ee_pos", "ee_rot", "ee_vel", "force", "ref_pos", "ref_vel",
                        "ref_acc"}
    arm = armlab.Model("urdf/scara3.urdf")
    target = arm.fk(obs["ref_pos"])[:3, 3]
    steps, truncated = 0, False
    while not truncated:
        obs, reward, terminated, truncated, info = env.step(np.zeros(3))
        assert not terminated
        assert reward == pytest.approx(-np.linalg.norm(obs["ee_pos"] - target), rel=1e-12)
        steps += 1
    assert steps == 10 and info["status"] == "completed" and info["t"] == pytest.approx(0.01)
    # A callable reward replaces the default one.
    env = ArmlabEnv("scenes/scara3_pd_gravity.toml", plant="analytic",
                    set={"plant.duration": 0.01}, reward=lambda o, a: o.t)
    env.reset()
    assert env.step(np.zeros(3))[1] == pytest.approx(0.001)


def test_force_target_enters_the_default_reward():
    env = ArmlabEnv("scenes/scara3_force_pi.toml", plant="analytic",
                    set={"plant.duration": 0.01}, observation="flat")
    normal, fd = env.simulation.force_target
    np.testing.assert_array_equal(normal, [0.0, 0.0, 1.0])
    assert fd == 0.5
    obs, _ = env.reset()
    assert obs.shape == (len(env.flat_names),)
    out, reward, *_ = env.step(np.zeros(3))
    o = env.simulation.observation()
    expected = -np.linalg.norm(o.ee_pos - o.ref.pos) - abs(o.force[2] - 0.5)
    assert reward == pytest.approx(expected, rel=1e-12)
