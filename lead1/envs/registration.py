"""The project's tasks as registered Gymnasium ids (imported by ``import lead1``).

    import gymnasium as gym
    import lead1                                  # registers the ids below
    env = gym.make("lead1/Task08-v0")
    env = gym.make("lead1/Grid-v0", task="my.toml")

``lead1/Task01-v0`` ... ``lead1/Task10-v0`` are the paper's ten tasks, with
``max_episode_steps`` their step cap (read from the task files here: a few small TOML
files, no Prolog, no matplotlib). ``lead1/Grid-v0`` takes any task (``task=``: a task
file, a number or a name); its step cap is only known once the file is read, so its entry
point wraps the env in ``TimeLimit(step_cap)`` itself (the env truncates at the step cap
too, with or without the wrapper).

:func:`make` is ``gym.make`` with the project's errors: an unknown id, or an id whose
creation fails inside Gymnasium, is one :class:`lead1.errors.InputError` line.
"""
from __future__ import annotations

import gymnasium as gym

from lead1.errors import InputError, Lead1Error

NAMESPACE = "lead1"
GRID_ID = f"{NAMESPACE}/Grid-v0"


def task_id(n: int) -> str:
    """The registered id of paper task ``n``: ``lead1/Task08-v0``."""
    return f"{NAMESPACE}/Task{n:02d}-v0"


def make_grid_env(task=None, render_mode: str | None = None, seed: int | None = None):
    """The entry point of ``lead1/Grid-v0``: ``GridEnv(task)`` in ``TimeLimit(step_cap)``."""
    from gymnasium.wrappers import TimeLimit

    from lead1.envs.grid_env import GridEnv

    if task is None:
        raise InputError(f"{GRID_ID}: needs a task, e.g. gym.make('{GRID_ID}', "
                         f"task='my.toml')")
    env = GridEnv(task, seed=seed, render_mode=render_mode)
    return TimeLimit(env, env.task.step_cap)


class TaskEnv:
    """The entry point of ``lead1/TaskNN-v0``: ``GridEnv(task NN)``. A ``task=`` given
    to ``gym.make`` for such an id is refused unless it is the id's own task (Gymnasium
    would pass it on, and build task 8 under the Task01 id); ``lead1/Grid-v0`` takes any."""

    def __init__(self, number: int):
        self.number = number

    def __call__(self, task=None, **kwargs):
        from lead1.envs.grid_env import GridEnv
        from lead1.envs.tasks import task_file

        if task is not None:
            own = task_file(self.number)
            if task_file(task).resolve() != own.resolve():
                raise InputError(f"{task_id(self.number)} is task {self.number}: it takes no "
                                 f"other task (task={task!r}); use gym.make('{GRID_ID}', "
                                 f"task={task!r})")
        return GridEnv(self.number, **kwargs)


def make(env_id: str, **kwargs):
    """``gym.make(env_id, **kwargs)``, raising one InputError line where Gymnasium would
    raise its own error (an unknown id, a version or namespace that does not exist, bad
    arguments). A ``MiniGrid-...`` id imports MiniGrid first (which registers its ids)."""
    if env_id.startswith("MiniGrid-") and env_id not in gym.registry:
        try:
            import minigrid  # noqa: F401
        except ImportError:
            raise InputError(f"--env {env_id}: needs the minigrid package") from None
    try:
        return gym.make(env_id, **kwargs)
    except Lead1Error:
        raise
    except gym.error.Error as e:
        raise InputError(f"--env {env_id}: {str(e).splitlines()[0]}") from None
    except TypeError as e:            # Gymnasium's wording of a bad keyword argument
        raise InputError(f"--env {env_id}: {str(e).splitlines()[0]}") from None


def env_task(env_id: str, epochs: int | None):
    """The task behind a registered id (the project's envs), or, for an env that has
    none, a stand-in naming the id (then ``epochs`` is needed); one InputError for an
    unknown id or an env no adapter knows."""
    from types import SimpleNamespace

    from lead1.envs.adapter import adapter_for
    from lead1.envs.tasks import Task

    env = make(env_id)
    try:
        adapter_for(env, env_id)
        task = getattr(env.unwrapped, "task", None)
    finally:
        env.close()
    if isinstance(task, Task):
        return task
    if epochs is None:
        raise InputError(f"--env {env_id}: --epochs is needed (this env has no task file)")
    return SimpleNamespace(name=env_id, epochs=epochs)


def register_all() -> None:
    """Register the ten tasks and ``lead1/Grid-v0`` (once; again is harmless)."""
    from lead1.envs.tasks import NUM_TASKS, load_task

    registry = gym.envs.registry
    for n in range(1, NUM_TASKS + 1):
        if task_id(n) not in registry:
            gym.register(task_id(n), entry_point=TaskEnv(n),
                         max_episode_steps=load_task(n).step_cap)
    if GRID_ID not in registry:
        gym.register(GRID_ID, entry_point="lead1.envs.registration:make_grid_env")


register_all()
