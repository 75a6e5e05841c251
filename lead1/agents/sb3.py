"""Deep-RL baselines: Stable-Baselines3's PPO and DQN, trained through the same env.

What a user would pick instead of LEAD1. Each trial trains one SB3 model from scratch on
the trial's env, seeded like every other agent's trial (the env's first
``reset(seed=seed)``, so the epochs are the same worlds, starts and goals). Every epoch
the model plays while it trains is a results row, as for the other agents, with
``train_steps``, the environment steps trained on so far; the row's optimal length and
``reached`` are the env's adapter's (:mod:`lead1.envs.adapter`), as for every agent. Training
stops after the trial's epochs or after ``train_steps`` steps (the budget), whichever
comes first.

What the policy observes (:func:`policy_env`):

- the project's :class:`lead1.envs.grid_env.GridEnv`: the percept as flat one-hot vectors
  (Gymnasium's ``FlattenObservation`` of the ``MultiDiscrete`` label indices: one block
  of ``len(labels)`` per cell);
- a MiniGrid env: what RL Baselines3 Zoo's MiniGrid entries use, MiniGrid's own
  ``FlatObsWrapper`` (its 7 x 7 x 3 partial view flattened, and the mission string one
  character a one-hot block: a ``Box`` of 2,835 values), with the Zoo's ``normalize:
  true`` for PPO (SB3's ``VecNormalize`` of observations and rewards, the Zoo's gamma).
  Not the full-world view LEAD1 gets (:mod:`lead1.envs.minigrid`): PPO plays as the
  Zoo's agents do.

Hyperparameters are RL Baselines3 Zoo's (``hyperparams/ppo.yml``, ``dqn.yml``; the
figures in docs/gymnasium.md): PPO's MiniGrid entry (``MiniGrid-Empty-Random-5x5-v0``'s
``minigrid-defaults``, which ``MiniGrid-DoorKey-5x5-v0`` takes unchanged, a small grid
world with a sparse goal reward), on GridEnv with no normalisation (one-hot inputs need
none); DQN's ``CartPole-v1`` entry (the Zoo has no grid world for DQN; CartPole is its
small discrete-action MLP task). Any of them can be changed with ``--param key=value``.

``n_envs``: the Zoo trains on 8 copies of the env; by default one is trained on here, so
that the epochs run in order and are the same worlds as every other agent's. With
``--param n_envs=8`` SB3 steps 8 copies in turn (copy ``j`` seeded ``seed + j``), the
epochs are the rows in the order they end, and ``train_steps`` counts every copy's
steps.

``normalize``: ``auto`` (the default) is the Zoo's choice above; ``on`` or ``off`` sets
SB3's ``VecNormalize`` of observations and rewards either way. Measured on MiniGrid
(benchmarks/README.md, "PPO on MiniGrid"): with the Zoo's normalisation PPO solved
DoorKey-5x5 in none of 4 trials of 100k steps (1 env or 8); with ``normalize=off`` and
one env it solved DoorKey-5x5 and Empty-Random-5x5 at the Zoo's published mean rewards.

Needs the optional extra ``deep`` (``pip install -e '.[deep]'``: stable-baselines3 and
torch 2.13.0, the CPU build); without it, ``--agent ppo`` is one error line.
"""
from __future__ import annotations

from lead1.agents.base import Agent, EpochStart, Percept
from lead1.errors import InputError

#: RL Zoo's PPO hyperparameters for MiniGrid (``minigrid-defaults``; its ``n_envs`` is a
#: parameter of every SB3 agent here, its ``normalize`` :func:`policy_env`'s).
PPO_DEFAULTS = {"n_steps": 128, "batch_size": 64, "gae_lambda": 0.95, "gamma": 0.99,
                "n_epochs": 10, "ent_coef": 0.0, "learning_rate": 2.5e-4, "clip_range": 0.2}
#: RL Zoo's DQN hyperparameters for CartPole-v1.
DQN_DEFAULTS = {"learning_rate": 2.5e-4, "batch_size": 512, "buffer_size": 100_000,
                "learning_starts": 0, "gamma": 0.99, "target_update_interval": 5000,
                "train_freq": 16, "gradient_steps": 4, "exploration_fraction": 0.06,
                "exploration_final_eps": 0.11}
#: ``normalize``: RL Zoo's choice for the env (:func:`policy_env`), or VecNormalize on or off.
NORMALIZE = ("auto", "on", "off")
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


def policy_env(env, adapter_name: str, algo: str):
    """``(env as the policy observes it, whether to normalise it)`` for an env of the
    adapter named ``adapter_name`` (see the module docstring)."""
    import gymnasium as gym

    if adapter_name in ("minigrid", "minigrid-native"):   # the same observation either way
        from minigrid.wrappers import FlatObsWrapper

        return FlatObsWrapper(env), algo == "PPO"
    return gym.wrappers.FlattenObservation(env), False


def _params_class(algo: str, defaults: dict):
    """The parameters of an SB3 agent as :func:`lead1.agents.params.make_params` reads
    them (text from ``--param`` converted to each default's type): ``train_steps``,
    ``n_envs``, then the algorithm's hyperparameters."""
    import dataclasses

    from lead1.agents.params import param

    fields = [("train_steps", int, param(DEFAULT_TRAIN_STEPS, lo=1)),
              ("n_envs", int, param(1, lo=1)),
              ("normalize", str, param("auto", choices=NORMALIZE))]
    fields += [(k, type(v), param(v)) for k, v in defaults.items()]
    return dataclasses.make_dataclass(f"{algo}Params", fields, frozen=True)


def _copy(env, agent: str):
    """Another instance of ``env``, made from its Gymnasium id."""
    from lead1.envs.registration import make

    spec = env.spec or env.unwrapped.spec
    if spec is None:
        raise InputError(f"{agent}: parameter 'n_envs' > 1 needs an env made from a "
                         f"Gymnasium id")
    return make(spec.id, **spec.kwargs)


class _SB3Agent(Agent):
    """Trains an SB3 model in ``train``; ``act`` is not how it is driven (SB3 runs the
    env itself), so :func:`lead1.runs.trial.run_trial` calls ``train`` instead."""

    algo = ""
    defaults: dict = {}
    drives_env = True

    def __init__(self, task, rng, **params):
        import dataclasses

        from lead1.agents.params import make_params

        self.task = task
        self.rng = rng
        given = make_params(_params_class(self.algo, self.defaults), params, self.name)
        self.hyper = dataclasses.asdict(given)
        self.train_steps = self.hyper.pop("train_steps")
        self.n_envs = self.hyper.pop("n_envs")
        self.normalize = self.hyper.pop("normalize")
        _sb3()                      # a missing extra is an error before the run starts
        self.trained_steps = 0

    def train(self, env, n_epochs: int, seed: int, on_epoch) -> None:
        """Train on ``env`` (a GridEnv or a MiniGrid env, not yet reset) for ``n_epochs``
        epochs or ``train_steps`` steps; ``on_epoch(steps, optimal, reached, train_steps)``
        after every finished epoch, ``optimal`` and ``reached`` as the env's adapter
        (:mod:`lead1.envs.adapter`) says.

        ``n_envs`` > 1: SB3 steps ``n_envs`` copies of the env in turn (made from the
        env's Gymnasium id; SB3 seeds copy ``j`` with ``seed + j``), and the epochs are
        reported in the order they end, ``train_steps`` counting the steps of every
        copy."""
        import gymnasium as gym
        sb3, torch = _sb3()
        from stable_baselines3.common.callbacks import BaseCallback
        from stable_baselines3.common.logger import Logger
        from stable_baselines3.common.monitor import Monitor
        from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

        from lead1.envs.adapter import adapter_for

        torch.set_num_threads(1)     # a shared 2-core machine
        done = {"epochs": 0}
        agent = self

        class Epochs(gym.Wrapper):
            """Reports every finished epoch (outside the observation wrapper: the rewards
            and infos it sees are the env's own)."""

            def __init__(self, env, adapter):
                super().__init__(env)
                self.adapter = adapter

            def reset(self, **kw):
                obs, info = self.env.reset(**kw)
                self.optimal, self.steps = self.adapter.epoch_info(info).optimal, 0
                return obs, info

            def step(self, action):
                obs, r, term, trunc, info = self.env.step(action)
                self.steps += 1
                agent.trained_steps += 1
                if (term or trunc) and done["epochs"] < n_epochs:
                    done["epochs"] += 1
                    on_epoch(self.steps, self.optimal,
                             self.adapter.reached(r, term, trunc, info), agent.trained_steps)
                return obs, r, term, trunc, info

        class Stop(BaseCallback):
            def _on_step(self) -> bool:
                return done["epochs"] < n_epochs

        copies = [env] + [_copy(env, self.name) for _ in range(self.n_envs - 1)]
        try:
            wrapped, normalize = [], False
            for e in copies:
                adapter = adapter_for(e)
                w, normalize = policy_env(e, adapter.name, self.algo)
                normalize = normalize if self.normalize == "auto" else self.normalize == "on"
                wrapped.append(Monitor(Epochs(w, adapter)))
            venv = DummyVecEnv([lambda w=w: w for w in wrapped])
            if normalize:            # RL Zoo's `normalize: true`: observations and rewards
                venv = VecNormalize(venv, gamma=self.hyper["gamma"])
            cls = getattr(sb3, self.algo)
            model = cls("MlpPolicy", venv, seed=seed, device="cpu", verbose=0, **self.hyper)
            # a logger of no outputs: SB3's default one makes a directory under the
            # system's temporary directory at every learn(), and leaves it there
            model.set_logger(Logger(folder=None, output_formats=[]))
            model.learn(total_timesteps=self.train_steps, callback=Stop())
        finally:
            for e in copies[1:]:
                e.close()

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
