"""Deep-RL baselines: Stable-Baselines3's PPO and DQN, trained through the same env.

What a user would pick instead of LEAD1. Each trial trains one SB3 model from scratch on
the task's own :class:`lead1.env.GridEnv`, seeded like every other agent's trial (the
env's first ``reset(seed=seed)``, so the epochs are the same worlds, starts and goals),
observing the percept as flat one-hot vectors (Gymnasium's ``FlattenObservation`` of the
``MultiDiscrete`` label indices: one block of ``len(labels)`` per cell). Every epoch the
model plays while it trains is a results row, as for the other agents, with
``train_steps``, the environment steps trained on so far. Training stops after the
task's epochs or after ``train_steps`` steps (the budget), whichever comes first.

Hyperparameters are RL Baselines3 Zoo's (``hyperparams/ppo.yml``, ``dqn.yml``) for the
closest tasks it has: PPO's ``MiniGrid-DoorKey-5x5-v0`` entry (a small grid world with a
sparse goal reward), with one env instead of 8 (so epochs run in order) and no
observation normalisation (one-hot inputs need none); DQN's ``CartPole-v1`` entry (the
Zoo has no grid world for DQN; CartPole is its small discrete-action MLP task). Any of
them can be changed with ``--param key=value``.

Needs the optional extra ``deep`` (``pip install -e '.[deep]'``: stable-baselines3 and
torch 2.13.0, the CPU build); without it, ``--agent ppo`` is one error line.
"""
from __future__ import annotations

from lead1.agents.base import Agent, EpochStart, Percept
from lead1.errors import InputError

#: RL Zoo's PPO hyperparameters for MiniGrid-DoorKey-5x5-v0 (n_envs 8 -> 1, no normalize).
PPO_DEFAULTS = {"n_steps": 128, "batch_size": 64, "gae_lambda": 0.95, "gamma": 0.99,
                "n_epochs": 10, "ent_coef": 0.0, "learning_rate": 2.5e-4, "clip_range": 0.2}
#: RL Zoo's DQN hyperparameters for CartPole-v1.
DQN_DEFAULTS = {"learning_rate": 2.5e-4, "batch_size": 512, "buffer_size": 100_000,
                "learning_starts": 0, "gamma": 0.99, "target_update_interval": 5000,
                "train_freq": 16, "gradient_steps": 4, "exploration_fraction": 0.06,
                "exploration_final_eps": 0.11}
#: Environment steps a trial may train on, by default.
DEFAULT_TRAIN_STEPS = 50_000


def _sb3():
    try:
        import stable_baselines3
        import torch
    except ImportError:
        raise InputError("the deep-RL agents need the optional extra 'deep': "
                         "pip install -e '.[deep]' (stable-baselines3, torch 2.13.0 CPU)") \
            from None
    return stable_baselines3, torch


class _SB3Agent(Agent):
    """Trains an SB3 model in ``train``; ``act`` is not how it is driven (SB3 runs the
    env itself), so :func:`lead1.experiment.run_trial` calls ``train`` instead."""

    algo = ""
    defaults: dict = {}
    drives_env = True

    def __init__(self, task, rng, **params):
        self.task = task
        self.rng = rng
        params = dict(params)
        self.train_steps = int(params.pop("train_steps", DEFAULT_TRAIN_STEPS))
        if self.train_steps < 1:
            raise InputError(f"{self.name}: parameter 'train_steps' must be >= 1, "
                             f"got {self.train_steps}")
        unknown = set(params) - set(self.defaults)
        if unknown:
            raise InputError(f"{self.name}: unknown parameter '{sorted(unknown)[0]}' "
                             f"(parameters: train_steps, {', '.join(self.defaults)})")
        self.hyper = {**self.defaults, **params}
        _sb3()                      # a missing extra is an error before the run starts
        self.trained_steps = 0

    def train(self, env, n_epochs: int, seed: int, on_epoch) -> None:
        """Train on ``env`` (a GridEnv, not yet reset) for ``n_epochs`` epochs or
        ``train_steps`` steps; ``on_epoch(steps, optimal, reached, train_steps)`` after
        every finished epoch."""
        import gymnasium as gym
        sb3, torch = _sb3()
        from stable_baselines3.common.callbacks import BaseCallback

        torch.set_num_threads(1)     # a shared 2-core machine
        done = {"epochs": 0}

        class Epochs(gym.Wrapper):
            """Reports every finished epoch; the model sees flat one-hot percepts."""

            def reset(self, **kw):
                obs, info = self.env.reset(**kw)
                self.optimal, self.steps = info["optimal"], 0
                return obs, info

            def step(self, action):
                obs, r, term, trunc, info = self.env.step(action)
                self.steps += 1
                agent.trained_steps += 1
                if (term or trunc) and done["epochs"] < n_epochs:
                    done["epochs"] += 1
                    on_epoch(self.steps, self.optimal, bool(term), agent.trained_steps)
                return obs, r, term, trunc, info

        class Stop(BaseCallback):
            def _on_step(self) -> bool:
                return done["epochs"] < n_epochs

        agent = self
        wrapped = Epochs(gym.wrappers.FlattenObservation(env))
        cls = getattr(sb3, self.algo)
        model = cls("MlpPolicy", wrapped, seed=seed, device="cpu", verbose=0, **self.hyper)
        model.learn(total_timesteps=self.train_steps, callback=Stop())

    # the Agent interface: not used (train drives the env)
    def begin_epoch(self, percept: Percept, start: EpochStart) -> None:
        raise NotImplementedError("SB3 agents are trained with train(), not stepped")

    def act(self, percept: Percept, reward: float) -> str:
        raise NotImplementedError("SB3 agents are trained with train(), not stepped")

    def end_epoch(self, percept: Percept, reward: float, reached: bool) -> None:
        raise NotImplementedError("SB3 agents are trained with train(), not stepped")

    def stats(self) -> dict:
        return {"train_steps": self.trained_steps, "hyperparameters": dict(self.hyper)}


class PPOAgent(_SB3Agent):
    """SB3's PPO (RL Zoo's MiniGrid-DoorKey-5x5 hyperparameters)."""

    name = "ppo"
    algo = "PPO"
    defaults = PPO_DEFAULTS


class DQNAgent(_SB3Agent):
    """SB3's DQN (RL Zoo's CartPole-v1 hyperparameters)."""

    name = "dqn"
    algo = "DQN"
    defaults = DQN_DEFAULTS
