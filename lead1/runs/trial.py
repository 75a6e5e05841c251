"""Trials of an agent on a task: one trial (:func:`run_trial`), and the trials of a run
with their results file (:func:`run_trials`, the body of ``lead1 run``).

One trial is ``task.epochs`` epochs of one agent, run exactly as
:mod:`lead1.agents.base` says::

    agent.begin_epoch(percept, EpochStart(goal_percept, given_by, shape, epoch, actions))
    while not done:
        action = agent.act(percept, reward)          # reward of the current percept
        percept, reward, terminated, truncated, info = env.step(action)
    agent.end_epoch(percept, reward, terminated)

The env is the task's :class:`lead1.envs.grid_env.GridEnv` (or any Gymnasium id an adapter knows,
``env_id``), driven in percepts and action names through its adapter
(:class:`lead1.envs.adapter.PerceptEnv`). Seeds: a trial is run from one seed (trial ``k`` of
a run seeded ``S`` uses ``S + k``, :func:`trial_seed`). The env's first
``reset(seed=seed)`` seeds it, so every agent of the same trial meets the same worlds,
starts and goals; the agent's generator is
:func:`agent_rng` ``(seed)``, an independent stream of the same seed. The same seed twice
gives the same rows.

Each epoch gives one results row (:mod:`lead1.runs.results`), epochs numbered from 0 as in
:class:`lead1.agents.base.EpochStart` (a plot's x axis shows ``epoch + 1``).
"""
from __future__ import annotations

import contextlib
from typing import Callable

import numpy as np

from lead1.agents.base import Agent, EpochStart, agent_class
from lead1.errors import InputError
from lead1.runs.results import ResultsWriter, make_row

_AGENT_STREAM = 0x6167656E74  # "agent": the agent's stream of a trial's seed


def trial_seed(seed: int, trial: int) -> int:
    """The seed of trial ``trial`` in a run seeded ``seed``: ``seed + trial``."""
    return seed + trial


def agent_rng(seed: int) -> np.random.Generator:
    """The agent's generator for a trial seeded ``seed`` (independent of the env's)."""
    return np.random.default_rng([_AGENT_STREAM, seed])


def make_agent(agent_name: str, task, seed: int, params: dict | None = None,
               env_id: str | None = None, **options) -> Agent:
    """``agent_class(agent_name)(task, agent_rng(seed), **params, **options)``: the agent
    of a trial seeded ``seed`` (``options``: an agent's own, e.g. LEAD1's ``model_in``).
    ``env_id``: the Gymnasium env it will act in; its kind's defaults
    (:mod:`lead1.envs.defaults`) lie beneath ``params``, which win."""
    from lead1.envs.defaults import with_env_defaults

    cls = agent_class(agent_name)
    return cls(task, agent_rng(seed), **with_env_defaults(env_id, agent_name, params),
               **options)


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
              env=None, env_id: str | None = None, view: str = "full") -> list[dict]:
    """Run one trial; its results rows, one per epoch (epochs numbered from 0).

    task: a :class:`lead1.envs.tasks.Task` (None with ``env_id``). agent_name: the registry
    name (and the rows' ``agent``). trial: its number (for the rows). seed: the trial's
    own seed (>= 0), from which the env and the agent's generator both derive. epochs:
    overrides ``task.epochs`` (required without a task). params: the agent's
    hyperparameters, over the env's kind's defaults with ``env_id`` (:func:`make_agent`;
    ignored when ``agent`` is given). progress: called with 1 after every
    epoch (e.g. a progress bar's advance). on_epoch: called with each row as soon as its
    epoch ends (e.g. a results appender). agent: a prebuilt agent to drive instead of
    building ``agent_name`` (its owner then closes it; one built here is closed here).
    on_step: called after every step with ``{"trial", "epoch", "step", "percept",
    "action", "next", "reward", "terminated", "truncated"}`` (``step`` from 1; percepts
    are tuples of label names). env: a Gymnasium env to run instead of ``GridEnv(task)``
    (e.g. one wrapped to record frames); env_id: run ``gym.make(env_id)`` instead, and
    write it in the rows' ``env`` field. Either goes through its adapter
    (:mod:`lead1.envs.adapter`); the env is seeded by its first ``reset(seed=seed)``.
    view: ``"full"`` (the adapter's percept) or ``"native"`` (a MiniGrid ``env_id`` seen
    through its own observation only, :mod:`lead1.envs.minigrid_native`).
    """
    from lead1.envs.adapter import PerceptEnv

    trial = _check_int("trial", trial, 0)
    seed = _check_int("seed", seed, 0)
    if task is None and epochs is None:
        raise InputError("epochs: needed for an env without a task")
    n_epochs = task.epochs if epochs is None else _check_int("epochs", epochs, 1)
    if env is None:
        if env_id is not None:
            from lead1.envs.registration import make

            env = make(env_id)
            if view == "native":
                from lead1.envs.minigrid_native import native_env

                env = native_env(env, env_id)
        else:
            from lead1.envs.grid_env import GridEnv

            env = GridEnv(task)
    penv = PerceptEnv(env, env_id=env_id)
    own = agent is None
    if own:
        agent = make_agent(agent_name, task, seed, params, env_id=env_id)
    vocabulary = penv.vocabulary
    shape, actions = vocabulary.shape, vocabulary.actions
    rows: list[dict] = []

    def add_row(e, steps, optimal, reached, **extra):
        row = make_row(penv.task_name, agent_name, trial, seed, e, steps,
                       None if optimal is None else int(optimal), bool(reached), env_id)
        row.update(extra)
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
            note = {} if start.optimal_note is None else {"optimal_note": start.optimal_note}
            add_row(e, steps, start.optimal, reached, **note)
    finally:
        if own:
            agent.close()
        penv.close()
    return rows


def run_trials(task, agent_name: str, trials: int, epochs: int | None = None, seed: int = 0,
               out=None, params: dict | None = None, *, model_in=None, model_out=None,
               trace=None, agent_factory: Callable | None = None,
               on_start: Callable[[int], None] | None = None,
               progress: Callable[[int], None] | None = None,
               on_step: Callable[[dict], None] | None = None,
               env_id: str | None = None, record=None,
               inputs: dict | None = None, view: str = "full") -> list[dict]:
    """The trials ``0..trials-1`` of ``agent_name`` on ``task`` (a :class:`lead1.envs.tasks.Task`),
    trial ``k`` seeded ``trial_seed(seed, k)``; their rows, also written to ``out`` (a
    results file, overwritten) as each epoch ends.

    Each trial gets a new agent, closed after its trial: by default the one
    :func:`make_agent` builds (``params`` its parameters); ``agent_factory(task, trial,
    seed)`` may build it instead. LEAD1's options: ``model_in`` (a model file every
    trial's agent starts from), ``model_out`` (where the last trial's model is saved,
    after it), ``trace`` (a file of one JSON line per step).

    Files (:mod:`lead1.outputs`): no output may name an input or another output, and
    each is checked writable before anything runs; every output is written whole when
    the run ends without an error, and left as it was otherwise.

    The first agent is built before anything else happens, so that bad parameters leave
    no file; then ``on_start(total epochs)`` is called (e.g. to show a progress bar), and
    ``progress(1)`` after every epoch.

    ``env_id``: run that Gymnasium id (:func:`lead1.envs.registration.env_task` gives the
    ``task`` to pass with it). ``record``: a :class:`lead1.envs.record.Recording` that wraps each
    trial's env to write GIFs of chosen epochs; every GIF it will write is checked
    with the other outputs before the run. ``inputs``: other files the command read
    (``{"TASK": path}``), which no output may name. ``view``: ``"full"`` or ``"native"``
    (MiniGrid's own observation; LEAD1 then builds its own map,
    :class:`lead1.agents.egomap.EgoMapAgent`).
    """
    from lead1.model.world_model import experience_path, model_outputs
    from lead1.outputs import check_files, write_whole

    n_epochs = epochs or task.epochs
    lead1_options = {"model_in": model_in, "model_out": model_out, "trace": trace}
    if agent_name != "lead1" and any(v is not None for v in lead1_options.values()):
        given = ", ".join(k for k, v in lead1_options.items() if v is not None)
        raise InputError(f"{given}: only for the lead1 agent")
    inputs = {**(inputs or {}), "--model-in": model_in}
    if model_in is not None:    # read when it is there; never written over either way
        inputs["the experience file of --model-in"] = experience_path(model_in)
    if view not in ("full", "native"):
        raise InputError(f"--view: full or native, not {view!r}")
    if view == "native" and (env_id is None or record is not None):
        raise InputError("--view native: only with --env (a MiniGrid id), without --record")
    outputs = {"--out": out, "--trace": trace, **model_outputs(model_out, "--model-out")}
    directories = {}
    if record is not None:      # the GIFs are known before the run: their names checked now
        directories["--record"] = record.directory
        outputs.update({f"--record {p}": p
                        for p in record.planned(task, agent_name, trials)})
    check_files(inputs, outputs, directories)
    if agent_name == "lead1" and agent_factory is None:
        from lead1.agents.lead1 import Lead1Config

        Lead1Config.from_params(params or {})  # bad parameters: before any file is opened
    # every output is written whole when the run ends well, else left as it was
    with contextlib.ExitStack() as stack:
        trace_fh = (stack.enter_context(write_whole(trace, "trace file"))
                    if trace is not None else None)
        build = agent_factory
        if build is None:
            options = ({"model_in": model_in, "trace": trace_fh} if agent_name == "lead1"
                       else {})

            def build(t, k, s):
                if view == "native" and agent_name == "lead1":
                    from lead1.agents.egomap import EgoMapAgent
                    from lead1.envs.defaults import with_env_defaults

                    return EgoMapAgent(t, agent_rng(s),
                                       **with_env_defaults(env_id, agent_name, params,
                                                           view="native"),
                                       **options)
                return make_agent(agent_name, t, s, params, env_id=env_id, **options)

        agent = build(task, 0, trial_seed(seed, 0))
        stack.callback(lambda: agent is not None and agent.close())
        writer = stack.enter_context(ResultsWriter(out)) if out else None
        if on_start is not None:
            on_start(trials * n_epochs)
        rows: list[dict] = []
        for k in range(trials):
            s = trial_seed(seed, k)
            if agent is None:
                agent = build(task, k, s)
            try:
                env = None if record is None else record.env(task, env_id, agent_name, k,
                                                             agent)
                rows += run_trial(task, agent_name, trial=k, seed=s, epochs=n_epochs,
                                  agent=agent, on_epoch=writer, on_step=on_step,
                                  progress=progress, env=env, env_id=env_id, view=view)
                if model_out is not None and k == trials - 1:
                    agent.save(model_out)
            finally:
                agent.close()
                agent = None
    return rows
