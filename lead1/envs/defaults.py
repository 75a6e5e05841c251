"""Agent defaults by kind of environment: what ``lead1 run --env ID`` runs with no
``--param``.

Each adapter class may declare ``defaults``, a mapping ``{agent name: {param: value}}``:
the parameters that kind of env needs beyond the agent's own defaults (the paper's).
The MiniGrid adapter (:class:`lead1.envs.minigrid.MiniGridAdapter`) declares LEAD1's
MiniGrid configuration, the one the MiniGrid and suite benchmarks measured (the native
adapter, :mod:`lead1.envs.minigrid_native`, the same without the six measured on the full
view only: ``view="native"`` below); the project's
grid envs (the paper's ten tasks, task files, ``lead1/TaskNN-v0``) declare none, so they
run the paper's defaults and their rows stay byte-identical.

:func:`env_defaults` is the one place they are applied (by
:func:`lead1.runs.trial.make_agent`, which every trial's agent comes from), *beneath* what
the caller gives: a ``--param`` or ``--search`` of the user's always wins.
"""
from __future__ import annotations

from lead1.envs.adapter import adapter_class, adapter_for

#: LEAD1 on MiniGrid and BabyAI (docs/minigrid.md#defaults-by-kind-of-environment): the
#: learner's ``relative`` order, exploration to actions never taken in a neighbourhood,
#: planning through unknown cells, trying now and then what the model cannot predict,
#: plans searched best-first on the goal test's distance bound (as short as breadth-first
#: ones; on SimpleCrossingS9N1 fewer steps to 20 in a row and a better ratio, elsewhere
#: the same episodes: measured, seed 7000). The node cap stays the agent's own (by world:
#: 32 x the world's cells): ``node_cap=auto`` gave the same episodes on Empty-5x5,
#: Empty-Random-6x6, LavaGapS5, DoorKey-5x5 and DoorKey-8x8 for 1.2-1.7 times the CPU.
#: ``goal_probe``: a goal that is an action taken somewhere (GoToObject's ``done`` beside
#: the object) is tested once per change without the step before it, which rewarded
#: plans may all have taken (a pick-up): GoToObject-6x6-N2, 5 trials, ratio 1.40 -> 1.12.
#: ``local_mission``: before a first reward, what is rewarded may depend on the mission,
#: so until there is a goal test local exploration counts a neighbourhood under another
#: mission as new (GoToDoor-5x5 seed 7302: the first reward in episode 11, not 30).
#: ``test_bounds=optimistic``: the goal test's distances as wide and the failure test's as
#: narrow as the stored pairs allow (RedBlueDoors-6x6, 5 trials: ratio 2.88 -> 1.00; the
#: same episodes on 20 other envs of the suite, one seed each: benchmarks/README.md).
#: ``local_merge``: an exploration search the node cap stops is run again counting the
#: places a put-down object may lie as one state (DoorKey-16x16 seed 7300: a 20-step plan
#: in 3,761 nodes, not 63,488; the cap stopped every such search and the agent walked at
#: random; with it, 5 of 5 episodes reached, 4 at or near the optimal length).
#: ``cap_rescue``: a goal search the node cap stopped, with no exploration plan either,
#: runs once more with ``node_cap=auto``'s growing cap before a random action
#: (KeyCorridorS3R2, 5 trials: 98% at 1.39 -> 100% at 1.13, 359 s a trial, not 685; on
#: 26 other envs of the suite, seed 7300, no such search ran: the same rows).
#: ``unknown_rescue``: with a goal test and no plan from any search, a plan to the nearest
#: outcome the model cannot predict before a random action (Fetch-5x5-N2, seed 7303: a
#: pick-up the model abstained on, 86% at 2.20 -> 96% at 1.12).
#: ``action_fallback``: a cell with no tree keeps its laws for the actions that have one
#: (ObstructedMaze's boxes, whose content the percept does not show).
#: These are also the defaults of MiniGrid's own observation (``--view native``,
#: :data:`LEAD1_NATIVE`), measured with them alone.
LEAD1_NATIVE: dict[str, object] = {"search": "relative", "explore": "local",
                                   "plan_unknown": "keep", "try_unknown": 0.2,
                                   "plan_heuristic": "distance", "p_rnd": 0.0,
                                   "goal_probe": True, "local_mission": True,
                                   "test_bounds": "optimistic", "local_merge": True,
                                   "cap_rescue": True, "unknown_rescue": True,
                                   "action_fallback": True}

#: The full view adds six learner and mission parameters, measured together
#: (benchmarks/README.md, "The six as MiniGrid's defaults"): PutNear-6x6-N2,
#: 5 trials, 4% at 4.14 -> 71% at 2.07 over 70 episodes, 99% at 1.14 over 200; the 28 envs
#: the defaults solved stay solved (UnlockPickup: 20 in a row after a median of 1,528
#: steps, not 3,829). ``own_first``: a subtree the shallowest its instances have, a split
#: on the cell's own label first (PutNear's ``drop`` in front: "an empty cell takes what
#: is carried"). ``colour_first`` and ``searched_laws``: an unseen label takes its colour
#: siblings' branch, and shared laws are read from the trees as searched, not as filled.
#: ``mission_relations``: what was tried in a neighbourhood is keyed by which of the
#: mission's objects it holds. ``goal_merge``: goal searches merge states that differ
#: only where nothing reads. ``goal_placed``: the goal and failure tests stop learning
#: from an episode once the object its mission's reward is placed by has vanished (a
#: PutNear target box toggled away is still rewarded beside). BlockedUnlockPickup, not
#: solved either way, reaches less with them.
LEAD1_MINIGRID: dict[str, object] = {**LEAD1_NATIVE, "own_first": True,
                                     "colour_first": True, "searched_laws": True,
                                     "mission_relations": True, "goal_merge": True,
                                     "goal_placed": True}

_ADAPTERS: dict[str, type] = {}


def _adapter(env_id: str) -> type:
    """The adapter class of the env ``env_id``: the env is made once to find it, and the
    answer kept (the defaults and the verdict both read it)."""
    if env_id not in _ADAPTERS:
        from lead1.envs.registration import make

        env = make(env_id)
        try:
            _ADAPTERS[env_id] = type(adapter_for(env, env_id))
        finally:
            env.close()
    return _ADAPTERS[env_id]


def adapter_defaults(adapter, agent_name: str) -> dict:
    """The defaults ``adapter`` (an instance or class) declares for ``agent_name``."""
    return dict(getattr(adapter, "defaults", {}).get(agent_name, {}))


def env_defaults(env_id: str | None, agent_name: str, view: str = "full") -> dict:
    """The parameters ``agent_name`` gets by default on the env ``env_id`` (none for
    ``None``, a paper's task run by number or file) seen in ``view``: ``"full"``, its
    adapter's percept, or ``"native"``, MiniGrid's own observation (the native adapter's
    defaults)."""
    if env_id is None:
        return {}
    if view == "native":  # the adapter by its registered name: no import of its module here
        return adapter_defaults(adapter_class("minigrid-native"), agent_name)
    return adapter_defaults(_adapter(env_id), agent_name)


def env_criterion(env_id: str | None):
    """The :class:`lead1.runs.results.Criterion` ``lead1 run`` judges the env ``env_id``
    by: its adapter's ``verdict`` (MiniGrid and BabyAI: the suite benchmark's), else the
    paper's (``None``, a paper's task, a task file, the project's grid envs)."""
    from lead1.runs.results import PAPER_CRITERION, Criterion

    if env_id is None:
        return PAPER_CRITERION
    return Criterion(**getattr(_adapter(env_id), "verdict", {}))


def with_env_defaults(env_id: str | None, agent_name: str, params: dict | None,
                      view: str = "full") -> dict:
    """``params`` over the env's defaults in ``view``: a key the caller gives wins."""
    return {**env_defaults(env_id, agent_name, view), **(params or {})}
