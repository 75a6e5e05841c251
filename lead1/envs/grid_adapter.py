"""The adapter of the project's own grid envs (:class:`lead1.envs.grid_env.GridEnv`): the
paper's tasks and any task file, under the contract of :mod:`lead1.envs.adapter`."""
from __future__ import annotations

from lead1.envs.adapter import PERCEPT_CACHE, EpochInfo, Percept
from lead1.errors import InputError
from lead1.model.vocabulary import Vocabulary


class GridAdapter:
    """The adapter of :class:`lead1.envs.grid_env.GridEnv` (the paper's tasks, any task file).

    Observations are label indices into ``env.label_names``; actions are indices into
    ``env.action_names``; the env's reward is already the paper's reinforcement (1 at a
    goal state, where the env terminates); ``reset``'s info carries the goal percept, how
    the task gives it and the epoch's BFS-optimal length.
    """

    name = "lead1-grid"

    def __init__(self, env=None):
        self._labels: tuple[str, ...] = ()
        self._actions: dict[str, int] = {}
        self._percepts: dict[bytes, Percept] = {}
        if env is not None:
            self.bind(env)

    def matches(self, env) -> bool:
        from lead1.envs.grid_env import GridEnv

        return isinstance(env.unwrapped, GridEnv)

    def bind(self, env) -> "GridAdapter":
        u = env.unwrapped
        self._labels = tuple(u.label_names)
        self._actions = {a: i for i, a in enumerate(u.action_names)}
        self._vocabulary = u.vocabulary
        self._task_name = u.task.name
        return self

    def direct(self, env):
        """The env itself when it is a bare GridEnv (no wrapper to see its steps): then
        :class:`lead1.envs.adapter.PerceptEnv` steps it in percepts and action names
        (``reset_percept``, ``step_percept``), with no observation array made and decoded
        again; None for a wrapped env, which is stepped through its wrappers."""
        return env if env is env.unwrapped else None

    def vocabulary(self, env=None) -> Vocabulary:
        return self._vocabulary

    def percept(self, obs) -> Percept:
        # one tuple per distinct observation: a trial meets few, and steps are many
        key = obs.tobytes()
        p = self._percepts.get(key)
        if p is None:
            if len(self._percepts) >= PERCEPT_CACHE:    # new worlds every epoch: bounded
                self._percepts.clear()
            labels = self._labels
            p = self._percepts[key] = tuple(labels[i] for i in obs.tolist())
        return p

    def action(self, name: str) -> int:
        try:
            return self._actions[name]
        except KeyError:
            raise InputError(f"unknown action {name!r}: this env's actions are "
                             f"{', '.join(self._actions)}") from None

    def reward(self, reward, terminated, truncated, info) -> float:
        return float(reward)

    def reached(self, reward, terminated, truncated, info) -> bool:
        return bool(terminated)

    def epoch_info(self, info) -> EpochInfo:
        return EpochInfo(info["goal_percept"], info["given_by"], info["optimal"])

    def task_name(self, env=None) -> str:
        return self._task_name
