"""PPO (and DQN) on MiniGrid (extra 'deep'): MiniGrid's flat observation for the policy,
the episodes it plays while training as results rows with the adapter's optimal length
and verdict. Skipped cleanly without stable-baselines3 (but the error line it gives then)."""
from __future__ import annotations

import importlib.util
import json

import pytest
from click.testing import CliRunner

from lead1.cli import main
from lead1.runs.trial import run_trial

deep = pytest.mark.skipif(importlib.util.find_spec("stable_baselines3") is None,
                          reason="extra 'deep' not installed")

EMPTY = "MiniGrid-Empty-5x5-v0"


@deep
def test_the_policy_sees_a_box_for_a_minigrid_env():
    """MiniGrid's Dict observation becomes FlatObsWrapper's Box (what RL Zoo's MiniGrid
    entries use), which SB3's own env checker accepts; PPO normalises it, DQN does not."""
    import gymnasium as gym
    import warnings

    from stable_baselines3.common.env_checker import check_env

    from lead1.envs.adapter import adapter_for
    from lead1.agents.sb3 import policy_env
    from lead1.envs.registration import make

    env = make(EMPTY)
    assert isinstance(env.observation_space, gym.spaces.Dict)
    wrapped, normalize = policy_env(env, adapter_for(env).name, "PPO")
    assert isinstance(wrapped.observation_space, gym.spaces.Box)
    assert wrapped.observation_space.shape == (7 * 7 * 3 + 96 * 28,)   # view + mission
    obs, _ = wrapped.reset(seed=0)
    assert wrapped.observation_space.contains(obs)
    assert normalize
    assert policy_env(env, "minigrid", "DQN")[1] is False
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")      # MiniGrid's own deprecation notices
        check_env(wrapped)


def _rows(seed, env_id=EMPTY, agent="ppo", train_steps=300, epochs=50, **params):
    return run_trial(None, agent, trial=0, seed=seed, epochs=epochs, env_id=env_id,
                     params={"train_steps": train_steps, **params} if agent != "adp"
                     else None)


@deep
def test_a_tiny_ppo_run_writes_rows_with_train_steps_optimal_and_reached():
    from lead1.envs.registration import make

    max_steps = make(EMPTY).unwrapped.max_steps
    rows = _rows(seed=2)
    assert rows
    total = 0
    for e, r in enumerate(rows):
        total += r["actions"]
        assert r["epoch"] == e and r["agent"] == "ppo" and r["env"] == EMPTY
        # steps trained on by the epoch's end; SB3 stops at the end of the rollout (of
        # n_steps 128) that crosses the budget
        assert r["train_steps"] == total <= 3 * 128
        assert r["optimal"] == 5                    # BFS: 2 forward, right, 2 forward
        # Empty-5x5 has no failure state: an episode ends at the goal or at the step cap
        assert r["reached"] == (r["actions"] < max_steps)
    assert any(r["reached"] for r in rows) and not all(r["reached"] for r in rows)


@deep
def test_seeded_ppo_runs_are_reproducible():
    assert _rows(seed=7) == _rows(seed=7)


@deep
@pytest.mark.parametrize("agent", ["ppo", "dqn"])
def test_deep_agents_meet_the_minigrid_layouts_of_every_other_agent(agent):
    """Seeded like every trial: the same layouts, episode by episode, as ADP's
    (Empty-Random's start is new every episode, so the optimal lengths tell the episodes
    apart)."""
    env = "MiniGrid-Empty-Random-5x5-v0"
    adp = [r["optimal"] for r in _rows(seed=3, env_id=env, agent="adp", epochs=4)]
    deep = [r["optimal"] for r in _rows(seed=3, env_id=env, agent=agent, epochs=4,
                                        train_steps=400)]
    assert len(deep) == 4 and deep == adp
    assert len(set(adp)) > 1


@deep
def test_run_env_ppo_writes_train_steps(tmp_path):
    out = tmp_path / "r.jsonl"
    res = CliRunner().invoke(main, ["run", "--env", EMPTY, "--agent", "ppo", "--epochs", "3",
                                    "--seed", "1", "--param", "train_steps=300",
                                    "--out", str(out)])
    assert res.exit_code == 0, res.output
    rows = [json.loads(x) for x in out.read_text().splitlines()]
    assert rows and all(r["env"] == EMPTY and "train_steps" in r for r in rows)


def test_without_the_extra_minigrid_ppo_is_one_line(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "stable_baselines3", None)   # import fails
    res = CliRunner().invoke(main, ["run", "--env", EMPTY, "--agent", "ppo",
                                    "--epochs", "3"])
    assert res.exit_code == 1
    assert res.output == ("lead1: error: the deep-RL agents need the optional extra 'deep': "
                          "pip install -e '.[deep]' (stable-baselines3, torch 2.13.0 CPU)\n")


@deep
def test_n_envs_copies_report_every_episode_with_every_copys_steps():
    """Two copies stepped in turn: every episode that ends is a row, in the order they end;
    its train_steps counts both copies' steps, so it runs ahead of the rows' actions."""
    env = "MiniGrid-Empty-Random-5x5-v0"
    rows = _rows(seed=4, env_id=env, train_steps=512, n_envs=2)
    steps = [r["train_steps"] for r in rows]
    assert steps == sorted(steps) and steps[-1] <= 512       # 2 rollouts of 2 x 128
    ahead = [r["train_steps"] - sum(x["actions"] for x in rows[:e + 1])
             for e, r in enumerate(rows)]
    assert min(ahead) >= 0 and max(ahead) > 0


@deep
def test_hyperparameters_from_the_command_line_are_numbers(tmp_path):
    out = tmp_path / "r.jsonl"
    res = CliRunner().invoke(main, ["run", "--env", EMPTY, "--agent", "ppo", "--epochs", "2",
                                    "--param", "learning_rate=1e-3", "--param", "n_steps=64",
                                    "--param", "train_steps=200", "--out", str(out)])
    assert res.exit_code == 0, res.output
    res = CliRunner().invoke(main, ["run", "--env", EMPTY, "--agent", "ppo",
                                    "--param", "n_envs=0", "--epochs", "2"])
    assert res.exit_code == 1
    assert res.output == "lead1: error: ppo: parameter 'n_envs' must be an integer >= 1, got 0\n"
    res = CliRunner().invoke(main, ["run", "--env", EMPTY, "--agent", "ppo",
                                    "--param", "normalize=yes", "--epochs", "2"])
    assert res.exit_code == 1
    assert res.output == ("lead1: error: ppo: parameter 'normalize' must be one of auto, on, "
                          "off, got 'yes'\n")


@deep
def test_normalize_off_is_not_the_zoos_default():
    """normalize=off trains without VecNormalize: other rows than the default's, the same
    as normalize=auto's on GridEnv (where the Zoo's choice is off)."""
    from lead1.envs.tasks import load_task

    assert _rows(seed=5, normalize="off") != _rows(seed=5)
    task = load_task(2)
    grid = [run_trial(task, "ppo", trial=0, seed=1, epochs=5,
                      params={"train_steps": 300, "normalize": n}) for n in ("auto", "off")]
    assert grid[0] == grid[1]
