"""Deep-RL baselines (extra 'deep'): PPO and DQN trained through the same env, their
training steps in the results rows. Skipped cleanly without stable-baselines3."""
from __future__ import annotations

import json

import pytest
from click.testing import CliRunner

from lead1.cli import main
from lead1.runs.trial import run_trial
from lead1.envs.tasks import load_task

pytest.importorskip("stable_baselines3", reason="extra 'deep' not installed")


@pytest.mark.parametrize("agent", ["ppo", "dqn"])
def test_deep_agent_trains_through_the_env(agent):
    task = load_task(2)
    rows = run_trial(task, agent, trial=0, seed=1, epochs=5,
                     params={"train_steps": 400})
    assert 1 <= len(rows) <= 5
    total = 0
    for e, r in enumerate(rows):
        total += r["actions"]
        assert r["epoch"] == e and r["optimal"] == 6 and r["agent"] == agent
        assert r["train_steps"] == total          # steps trained on by the epoch's end
    # the epochs are the task's own: a truncated one took the whole step cap
    assert all(r["reached"] or r["actions"] == task.step_cap for r in rows)


def test_run_ppo_writes_train_steps(tmp_path):
    out = tmp_path / "r.jsonl"
    res = CliRunner().invoke(main, ["run", "2", "--agent", "ppo", "--epochs", "3",
                                    "--param", "train_steps=300", "--out", str(out)])
    assert res.exit_code == 0, res.output
    rows = [json.loads(x) for x in out.read_text().splitlines()]
    assert rows and all("train_steps" in r for r in rows)


def test_training_leaves_no_directory_behind(tmp_path, monkeypatch):
    """SB3's default logger makes tmp/SB3-<date> at every learn(); the agent's has no
    outputs, so a run writes nothing outside what it was asked to write."""
    import tempfile
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    monkeypatch.delenv("SB3_LOGDIR", raising=False)
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    rows = run_trial(load_task(2), "ppo", trial=0, seed=1, epochs=2,
                     params={"train_steps": 200})
    assert rows
    assert list(scratch.iterdir()) == []


def test_deep_agent_bad_parameter_is_one_line():
    res = CliRunner().invoke(main, ["run", "2", "--agent", "dqn", "--param", "gama=0.9"])
    assert res.exit_code == 1
    assert res.output.startswith("lead1: error: dqn: unknown parameter 'gama'")
    assert res.output.count("\n") == 1


def test_without_the_extra_it_is_one_line(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "stable_baselines3", None)   # import fails
    res = CliRunner().invoke(main, ["run", "2", "--agent", "ppo"])
    assert res.exit_code == 1
    assert res.output == ("lead1: error: the deep-RL agents need the optional extra 'deep': "
                          "pip install -e '.[deep]' (stable-baselines3, torch 2.13.0 CPU)\n")


def test_sb3_accepts_the_multidiscrete_env_as_it_is():
    """SB3's own env checker passes on GridEnv, and PPO learns on the MultiDiscrete
    observations directly (it one-hot encodes each cell itself)."""
    import warnings

    from stable_baselines3 import PPO
    from stable_baselines3.common.env_checker import check_env
    from stable_baselines3.common.logger import Logger

    from lead1.envs.grid_env import GridEnv

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(GridEnv(8))
    model = PPO("MlpPolicy", GridEnv(8), n_steps=64, batch_size=32, device="cpu", seed=0)
    model.set_logger(Logger(folder=None, output_formats=[]))   # no tmp/SB3-<date> left
    model.learn(64)
    assert model.num_timesteps == 64


@pytest.mark.parametrize("agent", ["ppo", "dqn"])
def test_deep_agents_meet_the_epochs_of_every_other_agent(agent):
    """Seeded like every trial: the same worlds, starts and goals as ADP's, epoch by epoch
    (a variable task, so the optimal lengths tell the epochs apart)."""
    task = load_task(8)
    adp = [r["optimal"] for r in run_trial(task, "adp", trial=0, seed=3, epochs=8)]
    deep = [r["optimal"] for r in run_trial(task, agent, trial=0, seed=3, epochs=8,
                                            params={"train_steps": 3000})]
    assert deep == adp
