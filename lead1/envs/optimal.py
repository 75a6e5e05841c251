"""The optimal length of a MiniGrid or BabyAI episode, whatever its goal: a breadth-first
search over the environment's own dynamics to the first rewarded step.

    result = optimal(env)       # env: a MiniGrid env (any wrappers), just reset
    result.length               # the fewest actions to a reward, or None
    result.note                 # why None: "no reward within N states searched", ...

Two searches, one meaning (the fewest of the agents' actions from the episode's start to
a step the env rewards, never through a step that ends the episode without reward):

- **goal square** (:func:`lead1.envs.minigrid.optimal_plan`, fast): an env whose class
  keeps MiniGrid's own ``step`` (Empty, DoorKey, FourRooms, the crossings, MultiRoom,
  LockedRoom, DistShift, LavaGap) rewards exactly a step onto the goal square, so a
  search over a state of labels (position, direction, what is carried, every cell's
  object) with MiniGrid's rules re-stated is enough;
- **pickup target** (the same search, fast): an env whose class adds to MiniGrid's step
  exactly "a reward when the agent picks up ``self.obj``" (UnlockPickup,
  BlockedUnlockPickup, KeyCorridor, ObstructedMaze:
  :func:`pickup_target`) is searched over the same state of labels,
  that object marked and every box's contents in its label (a ``toggle`` opens a box
  into them); where its plan does not replay, the dynamics search below decides;
- **dynamics** (:func:`dynamics_plan`, general): every other env (Unlock,
  Fetch, GoTo*, PutNear, RedBlueDoors, every BabyAI level) rewards what
  its own ``step`` says, missions included: the search copies the env
  (``copy.deepcopy``) and calls its ``step`` for each action, so the env itself decides.
  A state is the agent's position, direction and carried object and every movable
  object's encoding (walls, goals, lava and floor never change; they are shared between
  copies, not copied). What a mission's checker remembers between steps (BabyAI's
  sequences: "open the red door, then ...") is not part of a state, so such a level may
  be merged with an earlier state and come out longer or with no plan; the replay
  below catches a plan that does not earn the reward.

Either plan is replayed in a copy of the real env (its full ``step``): the reward must
come at its last action and no earlier, or the length is None with the reason. Costs are
bounded: at most ``max_states`` states (:data:`MAX_STATES`) are searched, and a search
that stops there gives None with the reason, never a guess.
"""
from __future__ import annotations

import copy
from collections import deque
from dataclasses import dataclass

#: Most states one search over the dynamics visits (each costs up to six copies and
#: steps of the env, 0.5-6 ms by the objects it holds on a quiet machine;
#: benchmarks/README.md#the-suite); past it the episode's optimal is None ("no reward
#: within ... states searched"). 3,000 covers UnlockPickup and KeyCorridorS3R2 (under
#: 1,000) but not BlockedUnlockPickup (about 9,900) nor ObstructedMaze, whose searches
#: would cost more than LEAD1's episodes: those are pickup-target envs, searched over
#: labels first. The goal-square and pickup-target searches keep their own cap (200,000
#: states: they cost microseconds).
MAX_STATES = 3_000
#: Object types no action changes or moves: shared between the search's copies.
STATIC_TYPES = ("wall", "goal", "lava", "floor")


@dataclass(frozen=True)
class Optimal:
    """An episode's optimal length (None: unknown, ``note`` says why), how it was found
    (``"goal square"``, ``"pickup target"`` or ``"dynamics"``) and how many states were
    searched."""

    length: int | None
    method: str
    states: int = 0
    note: str | None = None
    plan: tuple[str, ...] | None = None


def keeps_minigrid_step(env) -> bool:
    """The env's class rewards exactly MiniGrid's own way, a step onto a goal square
    (it does not override ``MiniGridEnv.step``)."""
    from minigrid.minigrid_env import MiniGridEnv

    return type(env.unwrapped).step is MiniGridEnv.step


def _shared(u) -> dict:
    """A deepcopy memo that shares what no step changes: static objects, spaces, the spec,
    the render window (the random generator is copied: an env's step may draw from it)."""
    memo = {id(o): o for o in u.grid.grid if o is not None and o.type in STATIC_TYPES}
    for name in ("observation_space", "action_space", "mission_space", "spec", "window",
                 "surface", "clock"):
        v = getattr(u, name, None)
        if v is not None:
            memo[id(v)] = v
    return memo


def _no_obs():
    """The search's stand-in for ``gen_obs``: the search reads the env's state, never its
    observation (MiniGrid's 7 x 7 view costs most of a step)."""
    return None


def _key(u) -> tuple:
    """A state of the search: position, direction, carried object, movable objects."""
    cells = tuple((i, *o.encode()) for i, o in enumerate(u.grid.grid)
                  if o is not None and o.type not in STATIC_TYPES)
    carry = None if u.carrying is None else u.carrying.encode()
    return (int(u.agent_pos[0]), int(u.agent_pos[1]), int(u.agent_dir), carry, cells)


def pickup_target(env):
    """The object whose pick-up the env rewards, where its class's ``step`` is one of
    MiniGrid's that add exactly that to MiniGrid's own (UnlockPickup, BlockedUnlockPickup,
    KeyCorridor, ObstructedMaze: "reward and end the episode when the agent picks up
    ``self.obj``"); None for any other env."""
    from minigrid.envs.blockedunlockpickup import BlockedUnlockPickupEnv
    from minigrid.envs.keycorridor import KeyCorridorEnv
    from minigrid.envs.obstructedmaze import ObstructedMazeEnv
    from minigrid.envs.unlockpickup import UnlockPickupEnv

    u = env.unwrapped
    steps = (BlockedUnlockPickupEnv.step, KeyCorridorEnv.step, ObstructedMazeEnv.step,
             UnlockPickupEnv.step)
    return getattr(u, "obj", None) if type(u).step in steps else None


def dynamics_plan(env, actions: dict[str, int], max_states: int | None = None) -> Optimal:
    """A shortest sequence of ``actions`` (name -> the env's index) from the env's current
    state to a rewarded step, by breadth-first search over copies of the env stepped by
    its own ``step`` (see the module's docstring); ``max_states``: :data:`MAX_STATES`
    unless given."""
    max_states = MAX_STATES if max_states is None else max_states
    root = copy.deepcopy(env.unwrapped, _shared(env.unwrapped))
    root.gen_obs = _no_obs
    budget = root.max_steps - root.step_count      # truncation ends the episode
    parent: dict = {_key(root): None}
    frontier = deque([(root, _key(root), 0)])
    while frontier:
        u, key, depth = frontier.popleft()
        if depth >= budget:
            continue
        memo = _shared(u)
        spare = None             # a copy an action left as it was: the next one's start
        for name, index in actions.items():
            c = spare if spare is not None else copy.deepcopy(u, dict(memo))
            spare = None
            _, reward, terminated, truncated, _ = c.step(index)
            if reward > 0:
                plan = [name]
                while parent[key] is not None:
                    key, step = parent[key]
                    plan.append(step)
                return Optimal(len(plan), "dynamics", len(parent), None, tuple(plan[::-1]))
            if terminated or truncated:
                continue
            k = _key(c)
            if k == key:         # nothing moved (a wall ahead, nothing to pick up): reuse it
                c.step_count = u.step_count
                spare = c
                continue
            if k in parent:
                continue
            if len(parent) >= max_states:
                return Optimal(None, "dynamics", len(parent),
                               f"no reward within {max_states} states searched")
            parent[k] = (key, name)
            frontier.append((c, k, depth + 1))
    return Optimal(None, "dynamics", len(parent),
                   f"no rewarded step reachable ({len(parent)} states searched)")


def replay(env, plan, actions: dict[str, int]) -> str | None:
    """Play ``plan`` in a copy of ``env`` (its full ``step``): None if the reward comes at
    its last action and not before, else what went wrong."""
    c = copy.deepcopy(env.unwrapped)
    for i, name in enumerate(plan):
        _, reward, terminated, truncated, _ = c.step(actions[name])
        last = i == len(plan) - 1
        if reward > 0:
            return None if last else f"the replay was rewarded early, at action {i + 1}"
        if terminated or truncated:
            return f"the replay's episode ended without reward at action {i + 1}"
    return f"the replay of the {len(plan)}-action plan earned no reward"


def optimal(env, max_states: int | None = None, goal_square=None,
            actions: dict[str, int] | None = None) -> Optimal:
    """The optimal length of the episode ``env`` (a MiniGrid env, any wrappers) is at,
    from its current state, checked by replay (the module's docstring). ``goal_square``:
    the goal-square search (the adapter passes :func:`lead1.envs.minigrid.optimal_plan`),
    used where the env keeps MiniGrid's step and, with the env's rewarded object marked,
    where it rewards a pick-up (:func:`pickup_target`); without it
    every env is searched over its dynamics. ``actions``: the agents' actions (name ->
    the env's index), by default MiniGrid's 0-5; a mission env's adapter adds ``done``,
    which GoToDoor rewards."""
    from lead1.envs.minigrid_view import ACTIONS

    if actions is None:
        actions = {a: i for i, a in enumerate(ACTIONS)}   # MiniGrid's own indices
    if goal_square is not None and keeps_minigrid_step(env):
        plan = goal_square(env)                # its own cap: 200,000 states
        if plan is None:
            return Optimal(None, "goal square", note="no way onto a goal square found")
        result = Optimal(len(plan), "goal square", plan=tuple(plan))
    elif goal_square is not None and (target := pickup_target(env)) is not None:
        plan = goal_square(env, target=target)     # the same cap
        if plan is None:      # the dynamics search, capped lower, would find none either
            return Optimal(None, "pickup target", note="no pick-up of the env's object "
                           "found (a label search of at most 200000 states)")
        if replay(env, plan, actions) is None:
            return Optimal(len(plan), "pickup target", plan=tuple(plan))
        result = dynamics_plan(env, actions, max_states)   # a rule the labels miss
    else:
        result = dynamics_plan(env, actions, max_states)
    if result.length is None:
        return result
    wrong = replay(env, result.plan, actions)
    if wrong is not None:
        return Optimal(None, result.method, result.states, wrong)
    return result
