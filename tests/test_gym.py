"""The tasks as Gymnasium environments: registration, Gymnasium's own checker, spaces,
seeding, rendering, and bad input as one InputError line."""
from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import lead1  # noqa: F401  (registers the ids)
from lead1.envs.adapter import PerceptEnv, adapter_for
from lead1.envs.grid_env import GridEnv
from lead1.errors import InputError
from lead1.envs.registration import GRID_ID, make, task_id
from lead1.envs.tasks import load_task
from lead1.model.vocabulary import PAPER_ACTIONS, PAPER_LABELS

TASK_FILE = '''name = "hidden"
epochs = 3
step_cap = 40

[world]
kind = "fixed"
size = [4, 6]
layout = """
. . R . s .
. W . . . f
s . . T . .
. . f . R ."""
topology = "bounded"
view = "egocentric"

[start]
mode = "random"

[goal]
mode = "fixed"
position = [0, 5]
given_by = "reinforcement"
'''


def _checked(env):
    """check_env with every Gymnasium warning an error: the checker must find nothing."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)


@pytest.mark.parametrize("n", range(1, 11))
def test_check_env_on_every_task(n):
    env = gym.make(task_id(n))
    assert env.spec.max_episode_steps == load_task(n).step_cap
    _checked(env)
    env.close()


def test_check_env_on_grid_v0_with_a_task_file(tmp_path):
    path = tmp_path / "hidden.toml"
    path.write_text(TASK_FILE)
    env = gym.make(GRID_ID, task=str(path))
    u = env.unwrapped
    assert u.task.name == "hidden" and u.view_shape == (7, 11)   # bounded: 2H-1 x 2W-1
    assert u.observation_space.nvec.tolist() == [len(PAPER_LABELS)] * 77
    _checked(env)
    # the step cap (40) truncates an epoch that never reaches the goal
    env.reset(seed=0)
    steps, truncated = 0, False
    while not truncated:
        _, _, terminated, truncated, _ = env.step(PAPER_ACTIONS.index("left"))
        assert not terminated or truncated is False
        steps += 1
        if terminated:
            env.reset()
            steps = 0
    assert steps == 40


def test_spaces_and_names():
    env = GridEnv(load_task(8))
    assert env.action_space == gym.spaces.Discrete(4)
    assert env.action_names == PAPER_ACTIONS == env.metadata["action_names"]
    assert env.label_names == PAPER_LABELS == env.metadata["label_names"]
    assert isinstance(env.observation_space, gym.spaces.MultiDiscrete)
    assert env.observation_space.shape == (25,)


def test_observation_decodes_to_the_world_percept():
    env = GridEnv(load_task(10), seed=4)
    adapter = adapter_for(env)
    for _ in range(5):
        obs, info = env.reset()
        assert obs in env.observation_space
        assert adapter.percept(obs) == info["world"].percept(info["start"])
        for a in range(4):
            obs, *_ = env.step(a)
            assert adapter.percept(obs) == env.percept()
            if env._done:
                break


@pytest.mark.parametrize("n", [4, 5, 8, 9])
def test_seed_through_reset_equals_seed_at_construction(n):
    """reset(seed=s) goes through super().reset and gives the same epochs as the project's
    GridEnv(task, seed=s): Gymnasium's np_random is numpy's default_rng(s)."""
    a, b = GridEnv(load_task(n)), GridEnv(load_task(n), seed=7)
    for k in range(8):
        oa, ia = a.reset(seed=7 if k == 0 else None)
        ob, ib = b.reset()
        assert (ia["world"], ia["start"], ia["goal"]) == (ib["world"], ib["start"], ib["goal"])
        assert np.array_equal(oa, ob)
    assert a.np_random_seed == 7


def test_random_loop_of_1000_steps_on_task08():
    env = gym.make("lead1/Task08-v0")
    obs, info = env.reset(seed=0)
    env.action_space.seed(0)
    epochs, rewards = 1, 0.0
    for _ in range(1000):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert obs in env.observation_space
        assert reward == (1.0 if terminated else 0.0)
        rewards += reward
        if terminated or truncated:
            obs, info = env.reset()
            epochs += 1
    assert epochs > 1 and rewards >= 1
    env.close()


def test_render_ansi_and_rgb_array():
    env = gym.make("lead1/Task09-v0", render_mode="ansi")
    env.reset(seed=1)
    text = env.render()
    assert text.splitlines()[0].split() == ["world", "view"]
    assert "A" in text and "g" in text            # the agent; the goal states
    env = gym.make("lead1/Task10-v0", render_mode="rgb_array")
    env.reset(seed=1)
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    from lead1.envs.render import CELL, GAP
    h, w = env.unwrapped.task.world.size      # a torus: the view is as large as the world
    assert img.shape[:2] == (h * CELL + 1 + 2 * GAP, 2 * (w * CELL + 1) + 3 * GAP)
    u = env.unwrapped
    a = next(a for a in range(4) if u.world.step(u.position, u.action_names[a]) != u.position)
    env.step(a)
    assert not np.array_equal(img, env.render())  # the agent moved, and its view
    env = gym.make("lead1/Task01-v0")
    env.reset(seed=0)
    assert env.render() is None                   # no render mode: nothing drawn


def test_unknown_id_is_one_input_error():
    with pytest.raises(InputError) as e:
        make("lead1/Task11-v0")
    assert "\n" not in str(e.value) and "lead1/Task11-v0" in str(e.value)
    with pytest.raises(InputError):
        make("nowhere/Nothing-v0")


def test_task_file_with_errors_through_gym_make(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(TASK_FILE.replace("step_cap = 40", "step_cap = -1"))
    with pytest.raises(InputError) as e:
        gym.make(GRID_ID, task=str(bad))
    assert str(e.value) == f"{bad}: field 'step_cap': must be at least 1, not -1"
    with pytest.raises(InputError, match="needs a task"):
        gym.make(GRID_ID)


def test_action_out_of_range_is_one_input_error():
    env = gym.make("lead1/Task02-v0")
    env.reset(seed=0)
    for bad in (4, -1, 1.5, "up"):
        with pytest.raises(InputError) as e:
            env.step(bad)
        assert str(e.value).startswith(f"action {bad!r}: expected an integer in 0..3")
    penv = PerceptEnv(env)
    with pytest.raises(InputError, match="unknown action 'jump'"):
        penv.step("jump")


def test_env_without_an_adapter_is_one_input_error():
    with pytest.raises(InputError, match="no adapter for this environment"):
        PerceptEnv(gym.make("CartPole-v1"), env_id="CartPole-v1")
