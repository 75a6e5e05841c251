"""Trials of an agent on a task, and the results files they write (SPEC section 8).

One trial is ``task.epochs`` epochs of one agent, run exactly as
:mod:`lead1.agents.base` says::

    agent.begin_epoch(percept, EpochStart(goal_percept, given_by, shape, epoch, actions))
    while not done:
        action = agent.act(percept, reward)          # reward of the current percept
        percept, reward, terminated, truncated, info = env.step(action)
    agent.end_epoch(percept, reward, terminated)

The env is the task's :class:`lead1.env.GridEnv` (or any Gymnasium id an adapter knows,
``env_id``), driven in percepts and action names through its adapter
(:class:`lead1.adapters.PerceptEnv`). Seeds: a trial is run from one seed (trial ``k`` of
a run seeded ``S`` uses ``S + k``, :func:`trial_seed`). The env's first
``reset(seed=seed)`` seeds it, so every agent of the same trial meets the same worlds,
starts and goals; the agent's generator is
:func:`agent_rng` ``(seed)``, an independent stream of the same seed. The same seed twice
gives the same rows.

Epochs are numbered from 0 in results rows, as in :class:`lead1.agents.base.EpochStart`
(a plot's x axis shows ``epoch + 1``). A results row::

    {"task": "task01", "agent": "adp", "trial": 0, "seed": 0, "epoch": 0,
     "actions": 7, "optimal": 2, "reached": true}

``actions``: the actions the agent took in the epoch (at most ``task.step_cap``);
``optimal``: the BFS shortest path length of the epoch (``null`` for an env that knows
none); ``reached``: the goal was reached. Rows may end with :data:`OPTIONAL_FIELDS`.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Callable

import numpy as np

from lead1.agents.base import Agent, EpochStart, agent_class
from lead1.errors import InputError, read_text, where

#: The fields of a results row, in file order.
RESULT_FIELDS: tuple[str, ...] = (
    "task", "agent", "trial", "seed", "epoch", "actions", "optimal", "reached")
#: Fields a row has only sometimes, written after the others: ``env``, the Gymnasium id
#: of a ``--env`` run; ``train_steps``, a deep-RL agent's environment steps trained on
#: by the end of the epoch.
OPTIONAL_FIELDS: dict[str, type] = {"env": str, "train_steps": int}
#: How many final epochs of each trial the "solved" verdict pools (SPEC section 3).
LAST_EPOCHS = 50
#: Solved: pooled actions of the last epochs at most this many times their optimal sum.
SOLVED_RATIO = 1.5

_AGENT_STREAM = 0x6167656E74  # "agent": the agent's stream of a trial's seed


def trial_seed(seed: int, trial: int) -> int:
    """The seed of trial ``trial`` in a run seeded ``seed``: ``seed + trial``."""
    return seed + trial


def agent_rng(seed: int) -> np.random.Generator:
    """The agent's generator for a trial seeded ``seed`` (independent of the env's)."""
    return np.random.default_rng([_AGENT_STREAM, seed])


def make_agent(agent_name: str, task, seed: int, params: dict | None = None) -> Agent:
    """``agent_class(agent_name)(task, agent_rng(seed), **params)``."""
    cls = agent_class(agent_name)
    return cls(task, agent_rng(seed), **(params or {}))


def _check_int(name: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise InputError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def run_trial(task, agent_name: str, trial: int, seed: int, epochs: int | None = None,
              params: dict | None = None,
              progress: Callable[[int], None] | None = None,
              on_epoch: Callable[[dict], None] | None = None,
              agent: Agent | None = None,
              on_step: Callable[[dict], None] | None = None,
              env=None, env_id: str | None = None) -> list[dict]:
    """Run one trial; its results rows, one per epoch (epochs numbered from 0).

    task: a :class:`lead1.tasks.Task` (None with ``env_id``). agent_name: the registry
    name (and the rows' ``agent``). trial: its number (for the rows). seed: the trial's
    own seed (>= 0), from which the env and the agent's generator both derive. epochs:
    overrides ``task.epochs`` (required without a task). params: the agent's
    hyperparameters (ignored when ``agent`` is given). progress: called with 1 after every
    epoch (e.g. a progress bar's advance). on_epoch: called with each row as soon as its
    epoch ends (e.g. a results appender). agent: a prebuilt agent to drive instead of
    building ``agent_name`` (its owner then closes it; one built here is closed here).
    on_step: called after every step with ``{"trial", "epoch", "step", "percept",
    "action", "next", "reward", "terminated", "truncated"}`` (``step`` from 1; percepts
    are tuples of label names). env: a Gymnasium env to run instead of ``GridEnv(task)``
    (e.g. one wrapped to record frames); env_id: run ``gym.make(env_id)`` instead, and
    write it in the rows' ``env`` field. Either goes through its adapter
    (:mod:`lead1.adapters`); the env is seeded by its first ``reset(seed=seed)``.
    """
    from lead1.adapters import PerceptEnv

    trial = _check_int("trial", trial, 0)
    seed = _check_int("seed", seed, 0)
    if env is None:
        if env_id is not None:
            from lead1.gym_registration import make

            env = make(env_id)
        else:
            from lead1.env import GridEnv

            env = GridEnv(task)
    penv = PerceptEnv(env, env_id=env_id)
    if task is None and epochs is None:
        raise InputError("epochs: needed for an env without a task")
    n_epochs = task.epochs if epochs is None else _check_int("epochs", epochs, 1)
    own = agent is None
    if own:
        agent = make_agent(agent_name, task, seed, params)
    vocabulary = penv.vocabulary
    shape, actions = vocabulary.shape, vocabulary.actions
    rows: list[dict] = []

    def add_row(e, steps, optimal, reached, **extra):
        row = {"task": penv.task_name, "agent": agent_name, "trial": trial, "seed": seed,
               "epoch": e, "actions": steps,
               "optimal": None if optimal is None else int(optimal),
               "reached": bool(reached), **extra}
        if env_id is not None:
            row["env"] = env_id
        rows.append(row)
        if on_epoch is not None:
            on_epoch(row)
        if progress is not None:
            progress(1)

    try:
        if getattr(agent, "drives_env", False):     # a deep-RL trainer runs the env itself
            agent.train(penv.env, n_epochs, seed, lambda steps, optimal, reached, trained:
                        add_row(len(rows), steps, optimal, reached, train_steps=trained))
            return rows
        for e in range(n_epochs):
            percept, start, _ = penv.reset(seed=seed if e == 0 else None)
            agent.begin_epoch(percept, EpochStart(start.goal_percept, start.given_by, shape,
                                                  e, actions, vocabulary))
            reward = 0.0
            steps = 0
            terminated = truncated = False
            while not (terminated or truncated):
                action = agent.act(percept, reward)
                nxt, reward, terminated, truncated, info = penv.step(action)
                steps += 1
                if on_step is not None:
                    on_step({"trial": trial, "epoch": e, "step": steps, "percept": percept,
                             "action": str(action), "next": nxt, "reward": reward,
                             "terminated": terminated, "truncated": truncated})
                percept = nxt
            reached = info["reached"]
            agent.end_epoch(percept, reward, reached)
            add_row(e, steps, start.optimal, reached)
    finally:
        if own:
            agent.close()
        penv.close()
    return rows


# --- results files --------------------------------------------------------------------

def _line(row: dict) -> str:
    try:
        out = {k: row[k] for k in RESULT_FIELDS}
        for k in OPTIONAL_FIELDS:
            if row.get(k) is not None:
                out[k] = row[k]
        return json.dumps(out) + "\n"
    except KeyError as e:
        raise InputError(f"results row without field {e.args[0]!r}: {row!r}") from None


class ResultsWriter:
    """Writes results rows, a whole line each, flushed as it is written.

    ``mode`` "w" (default) starts the file afresh, "a" appends. A run cut short leaves
    only whole lines behind. Use as a context manager, or call :meth:`close`.
    """

    def __init__(self, path, mode: str = "w"):
        if mode not in ("w", "a"):
            raise ValueError(f"mode must be 'w' or 'a', got {mode!r}")
        self.path = Path(path)
        try:
            self._fh = open(self.path, mode, encoding="utf-8")
        except OSError as e:
            raise InputError(f"{self.path}: cannot write: {e.strerror}") from None

    def write(self, row: dict) -> None:
        self._fh.write(_line(row))
        self._fh.flush()

    __call__ = write  # usable directly as run_trial(on_epoch=writer)

    def close(self) -> None:
        self._fh.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def write_results(path, rows, mode: str = "w") -> None:
    """Write ``rows`` to the results file ``path`` (JSON Lines, fields RESULT_FIELDS)."""
    with ResultsWriter(path, mode) as w:
        for row in rows:
            w.write(row)


_TYPES = {"task": str, "agent": str, "trial": int, "seed": int, "epoch": int,
          "actions": int, "optimal": int, "reached": bool}


def read_results(path) -> list[dict]:
    """The rows of the results file ``path``.

    Raises :class:`InputError` naming the file, the line and the field on a missing
    file, a line that is not a JSON object, a missing field, a value of the wrong type
    or a negative count (blank lines are skipped).
    """
    path = Path(path)
    text = read_text(path, "results")
    rows = []
    for n, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        try:
            obj = json.loads(line)
        except json.JSONDecodeError as e:
            raise InputError(f"{where(path, n)}: not a JSON line ({e.msg})") from None
        if not isinstance(obj, dict):
            raise InputError(f"{where(path, n)}: expected a JSON object, got "
                             f"{type(obj).__name__}")
        for key, typ in _TYPES.items():
            if key not in obj:
                raise InputError(f"{where(path, n, key)}: missing")
            v = obj[key]
            if key == "optimal" and v is None:   # an env without an optimal length
                continue
            if typ is int:
                ok = isinstance(v, int) and not isinstance(v, bool) and (key == "seed" or v >= 0)
            else:
                ok = isinstance(v, typ)
            if not ok:
                want = {str: "a string", bool: "true or false",
                        int: "an integer" if key == "seed" else "an integer >= 0"}[typ]
                raise InputError(f"{where(path, n, key)}: expected {want}, got {v!r}")
        row = {k: obj[k] for k in RESULT_FIELDS}
        for k, typ in OPTIONAL_FIELDS.items():
            if isinstance(obj.get(k), typ) and not isinstance(obj.get(k), bool):
                row[k] = obj[k]
        rows.append(row)
    return rows


def summarize(rows, last: int = LAST_EPOCHS) -> list[dict]:
    """Per (task, agent), pooled over trials: the last ``last`` epochs of every trial.

    Each entry: ``task``, ``agent``, ``trials``, ``epochs`` (pooled count), ``actions``
    and ``optimal`` (means per epoch), ``ratio`` (sum of actions / sum of optimal) and
    ``solved`` (ratio <= SOLVED_RATIO, SPEC section 3), ``success`` (the share of pooled
    epochs that reached the goal). Where a row has no optimal length (``null``: an env
    that knows none), ``optimal``, ``ratio`` and ``solved`` are None.
    """
    groups: dict[tuple, dict[tuple, list[dict]]] = {}
    for r in rows:
        groups.setdefault((r["task"], r["agent"]), {}).setdefault(
            (r["trial"], r["seed"]), []).append(r)
    out = []
    for (task, agent), trials in groups.items():
        tail = []
        for rs in trials.values():
            tail += sorted(rs, key=lambda r: r["epoch"])[-last:]
        acts = sum(r["actions"] for r in tail)
        success = sum(bool(r["reached"]) for r in tail) / len(tail)
        if any(r["optimal"] is None for r in tail):
            out.append({"task": task, "agent": agent, "trials": len(trials),
                        "epochs": len(tail), "actions": acts / len(tail), "optimal": None,
                        "ratio": None, "solved": None, "success": success})
            continue
        opt = sum(r["optimal"] for r in tail)
        ratio = acts / opt if opt else float("inf")
        out.append({"task": task, "agent": agent, "trials": len(trials), "epochs": len(tail),
                    "actions": acts / len(tail), "optimal": opt / len(tail), "ratio": ratio,
                    "solved": ratio <= SOLVED_RATIO, "success": success})
    return out
