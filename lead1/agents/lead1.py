"""The LEAD1 agent: the paper's behaviour control module (section 3.4), line by line.

Per time step, with the current percept and reinforcement::

    InstWM <- Update(<previous percept, action, current percept>)
    InstGT <- Update(<current percept, reinforcement>)
    IF anticipated percept != current percept THEN
        world model <- Learner(world model, InstWM); action queue <- {}
    IF Satisfy(current percept, goal test) THEN
        IF reinforcement = off THEN goal test <- Learner(InstGT); action queue <- {}
        ELSE return (the goal is reached: the epoch ends)
    IF action queue = {} THEN action queue <- Planner(world model, current percept, goal test)
    IF action queue = {} THEN action <- random action
    ELSE IF random < p_rnd THEN action <- random action; action queue <- {}
    ELSE action <- RemoveTopAction(action queue)
    anticipated percept <- Predict(world model, current percept, action)

The world model (one decision tree per percept cell) lives in Prolog (``lead1.model.world_model``);
``update`` stores the triple and rebuilds only the trees that mispredicted it, which is
the paper's "Learner(world model, InstWM)" on a surprise. The goal is either injected (the
goal percept: the test is equality) or induced from <percept, reward> pairs
(``lead1.model.goal_test``). Until the first reward there is no goal test: the agent explores.

Two things the pseudo-code leaves implicit, and what is done here:
- The goal test is learned when a reward arrives that the test does not predict (the
  first reward, or any false negative), as well as on a false positive (the paper's
  "reinforcement = off" branch). Without the first case there would never be a test.
- The epoch ends in the runner when the environment reports the goal; the last transition
  is still stored (``end_epoch``).
"""
from __future__ import annotations

import dataclasses
import itertools
import json
import math
import os
import time
from dataclasses import asdict, dataclass
from typing import IO

from lead1.agents.base import Agent, EpochStart, Percept
from lead1.agents.params import make_params, param
from lead1.errors import InputError
from lead1.model.vocabulary import PAPER_ACTIONS, paper_vocabulary
from lead1.model.world_model import SEARCHES

EXPLORE = ("random", "novelty", "unknown", "local")
UNKNOWN = ("prune", "keep")
HEURISTICS = ("none", "distance")
PLAN_STATES = ("whole", "view")
#: ``node_cap=auto``: the planner's cap grows with depth (per depth level, this many times
#: the world's cells)
NODE_CAP_AUTO = -1
AUTO_PER_CELL = 8

_model_ids = itertools.count(1)


@dataclass
class Lead1Config:
    """LEAD1's parameters, with their defaults.

    p_rnd: probability of a random action instead of the plan's next one (reconstructed:
        0.05, ``docs/reconstruction.md#planner-and-behaviour-control``).
    max_depth: MaxDepth of the decision trees: tests on a root-to-leaf path (paper: 3).
    search: tree search order, "paper" (first consistent tree in U order, the paper's),
        "shallowest" (the shallowest consistent tree; our extension) or "relative"
        (shallowest, its ties broken by the cell nearest the agent, laws shared by cells
        relative to the agent; our extension, ``docs/deviations.md#the-learner``).
    plan_depth: depth limit of the breadth-first planner (paper footnote 8: 15).
    node_cap: most search nodes expanded per plan; 0 (the default) means 10 x the number
        of view cells. A wrong model invents new percepts at every step, so duplicate
        pruning alone does not bound the search; a right one never needs more nodes than
        the world has cells (one percept per agent position), so a search past ten times
        that is chasing invented percepts. "auto" (our extension, ``docs/minigrid.md``):
        a cap that grows with depth, at most 8 x the world's cells per depth level (by
        the end of depth D, 8 x cells x (D + 1) nodes), so that a 60-step plan gets six
        times the room of a 10-step one while a search that widens early stops early.
    plan_heuristic: "none" (the default: breadth-first, the paper's) or "distance" (our
        extension, with a learned goal test: best-first on plan length plus a lower
        bound on the actions left, read from the goal test's distance literals, e.g.
        the goal label's distance from the agent for ``near(P, goal, 0)``; it assumes a
        label's distance from the agent changes by at most one per action, as moves and
        turns do in grid worlds; ``docs/minigrid.md``). Plans stay shortest.
    plan_states: what a state of the planner's search is: "whole" (the default: the
        whole percept, the paper's) or "view" (our extension, ``prolog/plan_view.pl``,
        ``docs/minigrid.md``): in an egocentric view that does not wrap, a pose (an
        offset and a rotation over the plan's start percept, composed along the path)
        and the few cells that differ from what the pose shows, so that a successor
        costs the cells the laws compute specially rather than the view's size. The same
        plans, except where two poses show the same percept (two states, where the whole
        percepts are one).
    node_budget: most nodes expanded when building one tree (0: no limit); a tree whose
        search runs out keeps no tree, its cell's predictions are unknown.
    time_limit: seconds allowed for building one tree (0: no limit).
    action_fallback: a cell with no consistent tree within max_depth keeps a tree for
        each action whose instances have one within max_depth - 1 (a split on the
        action at the root) and predicts nothing only for the other actions (our
        extension; False, the default: the cell predicts nothing for every action).
        ObstructedMaze's boxes hold a key or nothing, which the percept does not show:
        the cell in front has no tree, and without it the agent could predict no step
        at all once it had opened a box (``docs/deviations.md#the-learner``).
    colour_first: where a split never saw a label, the learner gives it the branch of
        its colour siblings (the same type and state in another colour, their subtree
        read in its colour) before that of the labels that behaved like it elsewhere
        (our extension; False, the default: the siblings decide only where those do
        not). A sibling's branch is read where swapping the two colours puts it: under
        a test "carrying key_grey" above the split, the grey door's law is evidence for
        the yellow door only under "carrying key_yellow"
        (``prolog/learner/tree_alike.pl``, ``docs/deviations.md#the-learner``).
    searched_laws: in search "relative", the laws shared by cells are read from the
        sampled cells' trees as searched, not as the fill of unseen values (above)
        completed them, so that a filled branch never becomes a law stated as data
        (our extension; False, the default; ``prolog/learner/tree.pl``, law_source/4).
    own_first: in search "relative", every subtree of a tree is the shallowest its
        instances have within the depth left (not the first found, in the order of
        nearness to the agent), and of the splits that give it, one on the cell's own
        label is tried before the agent's attributes: PutNear's `drop` at the cell in
        front is then "an empty cell takes what is carried, any other keeps its label",
        not a list of the objects carried (our extension; False, the default;
        ``prolog/learner/tree_search.pl``, own_rank/2).
    learn_budget: seconds of tree search per step, all trees together (0: no limit); it
        bounds the agent's total learning time. Trees not rebuilt within it keep their
        previous version (they may mispredict the step's transition) and are rebuilt
        at their next misprediction.
    explore: what the agent does with no plan to the goal: "random" (the paper's: a
        random action) or "novelty" (our extension: plan to the nearest percept the
        model cannot fully predict, i.e. an experience it lacks, and take a random
        action only where there is none; ``docs/minigrid.md#exploration``) or "unknown"
        (the same, to the nearest percept holding cells the model cannot predict only:
        "never been in" holds for every percept of a world drawn anew each episode) or
        "local" (to the nearest action never taken in its neighbourhood, the view's
        centre cell, the cell above it and the attributes: in a view that turns with the
        agent, what it stands on, faces and carries; blocked or not as predicted; or
        whose outcome the model cannot predict).
    local_mission: with ``explore=local`` and no goal test yet, a neighbourhood under
        another mission is another neighbourhood: the mission's slots are part of what
        was tried (our extension; False, the default: they change nothing an action
        does, so they only multiply what there is to try; once there is a goal test,
        it says what the mission means, and the slots are left out again). Before a
        first reward, what is rewarded may depend on the mission: GoToDoor-5x5 rewards ``done`` beside the mission's door
        only, and with the slots left out ``done`` beside each door was tried once under
        whatever mission held then, after which exploration had nothing left and random
        actions ended episode after episode (seed 7302: 30 episodes without a reward).
    mission_tries: with ``local_mission``, under how many missions at most a
        neighbourhood and action count as new (our extension; 0, the default: under
        every one). PutNear-6x6-N2 draws one of hundreds of missions ("put the red ball
        near the grey box") each episode, so under each new one every action was new
        where the agent stood: it tried the seven there and at its next cells, never
        carried an object far enough to be rewarded, and had no goal test after 70
        episodes (seed 7300: 0 of 70 reached; 48% over the last 50 with the slots left
        out).
    mission_relations: with ``local_mission``, the mission's slots in a neighbourhood
        are read as which of the mission's objects the cells and attributes of the
        neighbourhood hold, and the seven other cells around the agent's as the objects
        they hold together (the planner's, ``prolog/goal.pl`` ``mission_key/3``; our
        extension; False, the default: the slots' words; ignored with
        ``mission_tries``, and where the percept has no mission slots: an env with one
        fixed mission). ``done`` facing the red door under "go to the red door" and
        facing the blue door under "go to the blue door" are then the same try, where
        the words made every mission a neighbourhood of its own: LockedRoom ("get the
        red key from the blue room, ...", colours drawn each episode) tried the seven
        actions anew in each neighbourhood of each episode, and reached none of 30
        episodes (seed 7300). The ring is what GoToObject rewards (``done`` with the
        object beside the agent, not only ahead): without it, 70% at 2.40 over its
        last 50 episodes (seed 7300), where the words give 100% at 1.02.
    try_unknown: probability, at a step where the agent has a plan, of taking instead an
        action whose outcome the model cannot fully predict in the current percept (its
        prediction holds unknown cells; uniform among those, never one it predicts to
        fail; the plan's action if there is none), the plan then dropped (our extension;
        0, the default, is the paper's behaviour). A model that abstains on an experience
        the agent's plans avoid (forward while carrying a key, when every plan so far
        dropped it first) is never completed by following its plans; trying such actions
        completes it, and costs nothing once the model predicts every action it meets
        (``docs/minigrid.md#exploration``).
    plan_unknown: what the planner does with a predicted percept holding cells the model
        cannot predict, with a learned goal test: "prune" (the default: a dead end,
        ``docs/deviations.md#planner-and-behaviour-control``) or "keep" (it is expanded;
        its unknown cells equal no label, so it is never a goal by them). In a big view a
        young model leaves a few far cells unknown on most paths, and pruning them all
        leaves only detours (``docs/minigrid.md#exploration``).
    goal_probe: after the goal test changes to one that reads the last action taken
        (``attr(P, last_action, done)``: the goal is an action taken somewhere), at the
        first goal plan whose last two actions are [a, last] with a != last, take
        ``last`` alone, once (our extension; False, the default, is the paper's
        behaviour). A goal test is induced from the rewarded
        episodes the agent's own plans made, so a step those plans always took before
        the last is in every positive, and the test may require it: GoToObject rewards
        ``done`` beside the mission's object, and after a first reward for ``pickup,
        done`` every later plan picked the object up first (a step more in every
        episode). The probe tests whether that step is needed; if it is not, the reward
        is a new positive and the test is refined; if it is, one negative (an episode,
        where ``last`` ends it). One probe per change of the goal test bounds the cost
        (``docs/minigrid.md#exploration``).
    test_bounds: how the goal and failure tests bound the distances they read, at each
        induction: "first" (the paper's: of the literals that exclude the same
        unrewarded percepts, the first in the preference order, often a distance met in
        the few rewarded percepts so far) or "optimistic" (our extension: the goal test
        as wide and the failure test as narrow as the stored percepts allow, so a goal
        is wherever no unrewarded percept rules it out and a failure only where every
        failure so far was; ``prolog/goal.pl``, step 5). RedBlueDoors-6x6 rewards
        opening the blue door after the red one and ends an episode without reward when
        the blue one opens first. Seed 7302 learned from its first rooms the failure
        test "the blue door open beside the agent and no open red door within 5" (the
        red door's distance there), and in a room with the doors farther apart it took
        the goal for a failure, found no plan, and took 242 random steps
        (``docs/minigrid.md#goal-and-failure-tests``).
    retry_capped: whether a search the node cap stopped (or Prolog's stack) is run again
        at the agent's next step: True (the paper's control: with no plan, search again
        at every step) or False (our extension): it waits, as one that searched every
        percept its model predicts does (always), until something the search depends on
        changes: a surprise, a tree rebuilt, the goal or failure test re-induced, another
        episode. In a big world whose goal the model cannot reach yet, every step of
        exploration otherwise pays a whole capped search (BabyAI-OpenDoor's 43 x 43 view:
        18,490 nodes, 20-80 s a step, before each one-node exploration plan).
    capped_wait: with ``retry_capped``, how many of the agent's next steps a search the
        node cap stopped (or Prolog's stack) skips before it runs again (our extension;
        0: none, the paper's control). A surprise, a tree rebuilt, a test re-induced or
        another episode ends the wait at once, as it ends ``retry_capped=False``'s; and
        as there, a waiting goal search is no capped one for ``cap_rescue``. The
        middle way between searching again at every step and waiting for a change:
        a big world's capped goal search costs seconds (LockedRoom's 37 x 37 view:
        13,690 nodes, 8-9 s), paid at every step of exploration.
    cap_rescue: whether, when the goal search was stopped by the node cap and exploration
        found no plan either, the goal search runs once more with the cap growing with
        the plan's depth (``node_cap=auto``'s) before the agent takes a random action
        (our extension, a MiniGrid default; False: the random action, the paper's). A
        search that fails so waits, as a capped one with ``retry_capped=False`` does,
        until something it depends on changes. KeyCorridorS3R2 seed 7304, episode 38:
        a 23-step plan (the key behind two doors, back, the locked door, the ball) past
        the cap of 1,690 nodes, every exploration search capped too (all the small
        world's neighbourhoods tried), and 270 random actions; ``node_cap=auto`` for
        every search planned it, and slowed a young model's learning on seed 7303 (every
        search widened to its cap). Over the suite's five seeds: 98% at 1.39 -> 100% at
        1.13.
    unknown_rescue: with ``explore=local`` and a goal test, when neither the goal search
        nor exploration (nor ``cap_rescue``'s search) found a plan, plan to the nearest
        predicted percept holding cells the model cannot predict (``explore=unknown``'s
        search, never through a percept it predicts whole to fail) before taking a
        random action (our extension, a MiniGrid default; False: the random action, the
        paper's). Where a tree abstains (two readings its data cannot tell apart), the
        step that would tell is one no plan takes: Fetch-5x5-N2 seed 7303 once picked a
        grey key up with a second grey key beside it, so what a pick-up of a grey key
        carries was predicted only with both there; the goal (the mission's object
        carried) could not be planned to, that pick-up had been tried, and the agent
        walked at random until a wrong pick-up ended the episode, in three of its last
        20. With it the agent picks the key up. Before a first goal test the random
        action stays: there every outcome is unknown to the goal.
    local_merge: with ``explore=local``, whether an exploration search the node cap
        stops is run again counting two predicted percepts that differ only where an
        object put down lies (beyond the agent's cell and the one ahead), where a door
        was opened or closed, or in an attribute nothing reads (a mission's last action)
        as one state (our extension, ``prolog/plan.pl``, "Merged states"), and, once one was in an
        episode, the episode's exploration searches merge from the start. False: every
        percept is a state. An object the agent can put down multiplies the states by
        the places it can lie: DoorKey-16x16 (31 x 31 view), carrying the key in the
        goal's room, the nearest action never taken was 20 steps away behind 63,488
        states, past the node cap, and the agent took random actions for hundreds of
        steps; merged, 3,761.
    goal_placed: in an env with missions, the goal and failure tests learn from an
        episode's pairs only until the object the mission's reward is placed by (the
        second it names, else the first: ``prolog/goal.pl`` ``mission_reference/3``)
        has gone: fewer grid cells hold it than at the episode's start and the agent
        does not carry it (our extension; False, the default: every pair). MiniGrid's
        PutNear rewards a drop beside where its target was placed, and a target box
        toggled vanishes, so from then on what is rewarded is on state the percept does
        not show. An object carried is not gone (but see placed_carried): GoToObject's
        agent picks its object up early in most episodes, and a reward after it is put
        down again is often where it was. The world model learns from every step.
    placed_carried: with goal_placed, the reference object counts as gone from the
        first step the agent carries it too, for the rest of the episode (our
        extension; False, the default). MiniGrid's GoToObject and BabyAI's `go to`
        reward `done` (or facing) beside where the object was placed: once it has
        been carried, a reward beside it or an unrewarded `done` beside it is on where
        it was, which the percept does not show.
    goal_merge: whether a search to the goal counts two predicted percepts that differ
        only in attributes nothing reads (no law of another cell, no term of the goal
        or failure test: a mission env's last action, where the tests do not name it)
        as one state (our extension, ``prolog/plan.pl`` ``unread_mask/4``). Exact: the
        same plan lengths in fewer nodes, where each action leaves its own last action
        on a state and so up to seven copies of it. False: every percept a state.
    frontier: on an egocentric map built from a partial view (``--view native``) with
        ``explore=local``: plan also to the map's frontier, the nearest state whose
        next view would show cells never seen (by MiniGrid's own visibility rule over
        the map, walls and closed doors hiding what lies behind them), the most of them
        among the states at that depth (our extension; no effect elsewhere: the full
        view has no unseen cells; ``docs/minigrid.md#the-native-view``). Without it the
        nearest action never taken with the cell ahead unseen, which a real step never
        meets (the cell ahead is always in view), leads the way: three left turns
        where one right turn shows the far side of the room.
    goal_twins: whether the goal and failure tests may read twin features, "the label
        of the cell at offset (DR, DC) is held by exactly one other cell"
        (``twin(P, DR, DC)`` and its negation; our extension, ``prolog/goal.pl``):
        "map" (the default) on an egocentric map built from a partial view (``--view
        native``) only, "on" everywhere, "off" nowhere (the paper's features). What it
        relates is the object ahead to the one of its kind seen elsewhere: MiniGrid's
        MemoryS7 rewards the step beside the object at the corridor's end that matches
        the one in the start room, which with distances and offsets alone takes a
        clause per kind and side, each learned from its own episodes; one twin literal
        covers them all. Elsewhere it only adds features (a label held by exactly two
        cells is rare), so it is not on by default in the full view, whose rows it could
        change.
    frontier_min: the fewest never-seen cells a state's next view must show to count
        as the frontier (6: of 4 to 8, the best on LavaGapS7 and SimpleCrossingS9N1
        over 5 seeds; at 1 the agent takes every turn that shows one more wall cell).
    world_scale: outside the paper's vocabulary (actions other than up, down, left,
        right: e.g. MiniGrid), the plan depth and node cap follow the world: depth at
        least 2 x (H + W) of the view, node cap at least 32 x the world's cells (an
        egocentric H x W view shows a world of ((H+1)/2) x ((W+1)/2) cells; turns
        multiply the states by four, a carried object and doors by a few more). The
        paper's worlds keep plan_depth and node_cap as given.
    """

    p_rnd: float = param(0.05, lo=0.0, hi=1.0)
    max_depth: int = param(3, lo=0, hi=10)
    search: str = param("paper", choices=SEARCHES)
    plan_depth: int = param(15, lo=1, hi=100)
    node_cap: int = param(0, lo=0, note="0: 10 x the view's cells; auto: grows with depth")
    node_budget: int = param(0, lo=0, note="0: no limit")
    time_limit: float = param(0.0, lo=0.0, note="0: no limit")
    action_fallback: bool = param(False)
    colour_first: bool = param(False)
    searched_laws: bool = param(False)
    own_first: bool = param(False)
    learn_budget: float = param(0.0, lo=0.0, note="0: no limit")
    explore: str = param("random", choices=EXPLORE)
    try_unknown: float = param(0.0, lo=0.0, hi=1.0)
    local_mission: bool = param(False)
    mission_tries: int = param(0, lo=0, note="0: no limit")
    mission_relations: bool = param(False)
    goal_merge: bool = param(False)
    goal_placed: bool = param(False)
    placed_carried: bool = param(False)
    plan_unknown: str = param("prune", choices=UNKNOWN)
    plan_heuristic: str = param("none", choices=HEURISTICS)
    plan_states: str = param("whole", choices=PLAN_STATES)
    goal_probe: bool = param(False)
    test_bounds: str = param("first", choices=("first", "optimistic"))
    retry_capped: bool = param(True)
    capped_wait: int = param(0, lo=0)
    cap_rescue: bool = param(False)
    unknown_rescue: bool = param(False)
    local_merge: bool = param(False)
    frontier: bool = param(True)
    frontier_min: int = param(6, lo=1)
    goal_twins: str = param("map", choices=("map", "on", "off"))
    world_scale: bool = param(True)

    @classmethod
    def from_params(cls, params: dict) -> "Lead1Config":
        """Build from text or values (as ``--param key=value`` gives), every one checked
        (``node_cap=auto`` is :data:`NODE_CAP_AUTO`)."""
        params = dict(params or {})
        auto = params.get("node_cap") == "auto"
        if auto:
            del params["node_cap"]
        config = make_params(cls, params, "lead1 agent")
        return dataclasses.replace(config, node_cap=NODE_CAP_AUTO) if auto else config


class Lead1Agent(Agent):
    """LEAD1: learns a world model of decision trees and plans with it by BFS."""

    name = "lead1"
    Params = Lead1Config

    def __init__(self, task, rng, *, model_in=None, trace: IO[str] | None = None, **params):
        self.config = Lead1Config.from_params(params)
        self.rng = rng
        self.task = task
        self._name = f"lead1_{next(_model_ids)}"
        self.shape = None
        self.model = None
        self.goaltest = None
        self.failtest = None               # learned from epochs that end without reward
        self._has_fail = False
        self._fail_started = False          # pairs go to the failure test from then on
        self._model_in = model_in
        self.trace = trace
        self.goal_percept: Percept | None = None
        self.actions: tuple[str, ...] = PAPER_ACTIONS   # the env's, from each EpochStart
        self.plan_seconds: list[float] = []    # wall time of every planner call
        self.plan_cpu_seconds: list[float] = []    # and its CPU time (this thread's)
        # plans that found nothing since the model or goal test last changed
        self._failed_plans: set = set()
        # searches ("goal", or the exploration goal) whose answer stands: one that
        # searched every percept its model predicts from where it started and found no
        # goal (while the agent follows those predictions: no surprise, no tree rebuilt,
        # the same goal and failure tests, the same episode, each percept it reaches is
        # one of them, so the same search would search part of that space and find none
        # again), and with retry_capped=False one the node cap stopped; each kind maps
        # to the step of the episode it stands until (inf: until something changes;
        # capped_wait: a capped search, that many steps on)
        self._settled: dict[str, float] = {}
        self._local_seen: set = set()      # (action, neighbourhood...) taken (explore=local)
        # (unseen label, opaque labels, view window, frontier_min) of an egocentric map
        # (EgoMapAgent sets it): the planner's frontier, with explore=local and frontier
        self.frontier_spec: tuple | None = None
        # whether the percepts are an egocentric map the agent builds (EgoMapAgent sets
        # it before the first epoch): goal_twins="map" turns twin features on there
        self.on_map = False
        self._local_cells: list[int] = []
        # local_mission: the same with the mission's slots, used while there is no goal test
        self._mission_seen: set = set()
        self._mission_cells: list[int] = []
        # mission_tries: each (action, neighbourhood) key tried, the missions it was tried
        # under; and where each value of a mission key comes from (the neighbourhood key,
        # or the mission's own slots)
        self._missions_of: dict[tuple, set] = {}
        self._worn: set[tuple] = set()     # the keys tried under mission_tries missions
        self._mission_only: list[int] = []
        self._mission_layout: list[tuple[bool, int]] = []
        self.counters = {"steps": 0, "plans": 0, "plans_found": 0, "plans_capped": 0,
                         "plan_nodes": 0, "surprises": 0, "trees_rebuilt": 0,
                         "goal_inductions": 0, "random_actions": 0, "fail_inductions": 0,
                         "novelty_plans": 0, "unknown_actions": 0, "goal_probes": 0,
                         "plans_out_of_memory": 0, "searches_skipped": 0,
                         "merged_searches": 0, "rescue_searches": 0, "rescue_plans": 0,
                         "unknown_plans": 0, "pairs_withheld": 0}
        self._probe_due = False            # goal_probe: the goal test changed since the last
        self._reset_epoch_state()

    # --- the parts -----------------------------------------------------------------

    def _ensure_model(self, shape, vocabulary=None):
        """The model (over the env's ``vocabulary``, or the paper's for ``shape``) and
        goal test, made at the first epoch."""
        from lead1.model.goal_test import GoalTest
        from lead1.model.world_model import WorldModel, experience_path

        if self.model is not None:
            if tuple(shape) != self.shape:
                raise InputError(f"lead1 agent: percept shape {tuple(shape)} differs from the "
                                 f"model's {self.shape}")
            return
        self.shape = tuple(shape)
        c = self.config
        self.model = WorldModel(self._name, vocabulary or self.shape, max_depth=c.max_depth,
                                      search=c.search, node_budget=c.node_budget or None,
                                      time_limit=c.time_limit or None,
                                      learn_budget=c.learn_budget or None,
                                      action_fallback=c.action_fallback,
                                      colour_first=c.colour_first,
                                      searched_laws=c.searched_laws,
                                      own_first=c.own_first)
        optimistic = c.test_bounds == "optimistic"
        twins = c.goal_twins == "on" or (c.goal_twins == "map" and self.on_map)
        self.goaltest = GoalTest(self._name, vocabulary or self.shape,
                                 bounds="widest" if optimistic else "first", twins=twins)
        self.failtest = GoalTest(self._name + "_fail", vocabulary or self.shape,
                                 bounds="narrowest" if optimistic else "first",
                                 twins=twins)
        actions = vocabulary.actions if vocabulary is not None else PAPER_ACTIONS
        cells = self.shape[0] * self.shape[1]
        h, w = self.shape                  # the view's centre, the cell above, attributes
        centre = (h // 2) * w + w // 2
        # the attributes, but the last action and a mission's slots: they change nothing
        # an action does (docs/minigrid.md#missions), so they would only multiply the
        # keys; with local_mission the slots count until there is a goal test
        ats = vocabulary.attributes if vocabulary else ()
        near = [1 + centre + d for d in (0, -w) if 0 <= centre + d < cells]
        self._local_cells = near + [cells + 1 + k for k, a in enumerate(ats)
                                    if not (a.startswith("mission_") or a == "last_action")]
        self._mission_cells = near + [cells + 1 + k for k, a in enumerate(ats)
                                      if a != "last_action"]
        self._mission_only = [i for i in self._mission_cells if i not in self._local_cells]
        # mission_relations: the cells around the agent's, read for the mission's objects
        self._ring = [1 + centre + dr * w + dc for dr in (-1, 0, 1) for dc in (-1, 0, 1)
                      if (dr, dc) not in ((0, 0), (-1, 0))
                      and 0 <= centre // w + dr < h and 0 <= centre % w + dc < w] \
            if c.mission_relations and self._mission_only and not c.mission_tries else []
        self._mission_layout = [(True, self._local_cells.index(i)) if i in self._local_cells
                                else (False, self._mission_only.index(i))
                                for i in self._mission_cells]
        self._mission_cells = self._mission_cells + self._ring   # (no mission_tries)
        self._depth = c.plan_depth
        auto = c.node_cap == NODE_CAP_AUTO
        self._cap = "auto" if auto else c.node_cap or 10 * cells
        world = cells                       # the world's cells the view shows
        if c.world_scale and tuple(actions) != PAPER_ACTIONS:
            self._depth = max(self._depth, 2 * (self.shape[0] + self.shape[1]))
            world = ((self.shape[0] + 1) // 2) * ((self.shape[1] + 1) // 2)
            if not auto:
                self._cap = max(self._cap, 32 * world)
        self._per_depth = AUTO_PER_CELL * world
        if self._model_in is not None:
            self.model.load(self._model_in)
            _check_fits(self._model_in, self.model.vocabulary,
                        vocabulary or paper_vocabulary(self.shape))
            resized = tuple(self.model.shape) != self.shape
            if resized:     # its relative law for this view, or a clear error
                old = self.model.shape
                try:
                    self.model.resize(self.shape)
                except InputError as e:
                    raise InputError(f"{self._model_in}: a model of {old[0]}x{old[1]} "
                                     f"percepts, but this task's view is {self.shape[0]}x"
                                     f"{self.shape[1]}, and {e}") from None
                self.goaltest.clear()       # the file's goal test names the old view's cells
                self.failtest.clear()
            self._has_fail = self.failtest.rule() is not None    # fail/1 of the file
            self._fail_started = self._has_fail
            sidecar = experience_path(self._model_in)
            if os.path.lexists(sidecar) and not resized:  # its transitions: of the old view
                # a directory, FIFO or device there is refused, not passed over
                self.model.load_experience(sidecar)

    def _reset_epoch_state(self):
        self.prev: Percept | None = None
        self.action: str | None = None
        self.anticipated: list | None = None
        self.queue: list[str] = []
        self.queue_to_goal = False         # the queue is a plan to the goal (not exploration)
        self.epoch = 0
        self.step_in_epoch = 0
        self._pending_trace: dict | None = None
        self._step_searches: list[dict] = []     # the planner calls of this step (--trace)
        self._settled = {}             # another episode: another world
        self._merging = False          # local_merge: this episode's searches merge
        # goal_placed: the mission's reference object at the episode's start (its cells),
        # and whether it has gone since (then no pair is evidence)
        self._placed: int | None = None
        self._moved = False

    def _plan(self, percept: Percept) -> list[str]:
        self.counters["plans"] += 1
        found, goal = [], None
        has_goal = self.goal_percept is not None or self.goaltest.rule() is not None
        if has_goal:
            found, goal = self._search(percept, None)
        self.queue_to_goal = bool(found)
        if not found and self.config.explore != "random":
            found, _ = self._search(percept, {"novelty": "novel", "unknown": "unpredicted",
                                              "local": "local"}[self.config.explore])
            if found:
                self.counters["novelty_plans"] += 1
        if not found and goal == "capped" and self.config.cap_rescue and self._cap != "auto":
            found, _ = self._search(percept, None, rescue=True)
            self.queue_to_goal = bool(found)
            if found:
                self.counters["rescue_plans"] += 1
        if not found and has_goal and self.config.unknown_rescue \
                and self.config.explore == "local":
            found, _ = self._search(percept, "unpredicted", once=True)
            if found:
                self.counters["unknown_plans"] += 1
        return found

    def _search(self, percept: Percept, novel: str | None,
                rescue: bool = False, once: bool = False) -> tuple[list[str], str]:
        """One planner call: to the goal, or (``novel``) to an experience the model lacks;
        ``rescue``: to the goal with the cap growing with depth (cap_rescue); ``once``: a
        search that finds nothing is not run again until what it depends on changes (as
        a rescue's; unknown_rescue). The plan and the planner's status (``skipped``: no
        call, its answer known)."""
        from lead1.model.planner import plan

        kind = "rescue" if rescue else novel or "goal"
        cells, seen = self._local_keys(percept)
        key = (tuple(percept), self.goal_percept, kind, len(seen), len(cells))
        if key in self._failed_plans:      # same model, same question: the same answer
            return [], "skipped"
        if self._settled.get(kind, 0) > self.step_in_epoch:
            # within a space searched whole: none again; or capped, and waiting
            self.counters["searches_skipped"] += 1
            if self.trace is not None:
                self._step_searches.append({"goal": kind, "status": "none", "nodes": 0,
                                            "seconds": 0.0, "skipped": True})
            return [], "skipped"
        t0, c0 = time.perf_counter(), time.thread_time()
        fail = self.failtest.model if self._has_fail and self.goal_percept is None else None
        injected = self.goal_percept is not None
        result = plan(self._name, percept, self.goal_percept, depth=self._depth,
                      node_cap="auto" if rescue else self._cap,
                      node_per_depth=self._per_depth, fail=fail,
                      explore=novel or None,
                      local=(cells, seen) if novel == "local" else None,
                      frontier=(self.frontier_spec if novel == "local"
                                and self.config.frontier else None),
                      unknown="prune" if injected or novel == "local" else self.config.plan_unknown,
                      heuristic="none" if injected or novel else self.config.plan_heuristic,
                      states=self.config.plan_states,
                      merge_movable=self._merge_mode() if novel == "local" else "none",
                      relate=(self._ring if novel == "local" and self._ring
                              and cells is self._mission_cells else None),
                      merge_unread=self.config.goal_merge and not novel)
        self.plan_seconds.append(time.perf_counter() - t0)
        self.plan_cpu_seconds.append(time.thread_time() - c0)
        if self.trace is not None:
            self._step_searches.append({"goal": "goal" if rescue else kind,
                                        "status": result["status"],
                                        "nodes": result["nodes"],
                                        "seconds": round(self.plan_seconds[-1], 4),
                                        **({"merged": True} if result["merged"] else {}),
                                        **({"rescue": True} if rescue else {})})
        self.counters["plan_nodes"] += max(0, result["nodes"])
        if result["status"] == "capped":
            self.counters["plans_capped"] += 1
        elif result["status"] == "memory":      # given up as a capped search is
            self.counters["plans_out_of_memory"] += 1
        if rescue:
            self.counters["rescue_searches"] += 1
        if result["merged"]:
            self.counters["merged_searches"] += 1
            self._merging = True
        if result["status"] == "found":
            self.counters["plans_found"] += 1
        if result["status"] != "found":
            self._failed_plans.add(key)
        if result["status"] == "none" and result["exhausted"]:
            self._settled[kind] = math.inf
        elif result["status"] in ("capped", "memory") and not self.config.retry_capped:
            self._settled[kind] = math.inf
        elif result["status"] in ("capped", "memory") and self.config.capped_wait:
            self._settled[kind] = self.step_in_epoch + self.config.capped_wait + 1
        elif (rescue or once) and result["status"] != "found":
            self._settled[kind] = math.inf     # once, until what the search depends on changes
        return list(result["actions"]), result["status"]

    def _merge_mode(self) -> str:
        """The planner's merge_movable for an exploration search (local_merge)."""
        if not self.config.local_merge:
            return "none"
        return "always" if self._merging else "on_cap"

    def _local_keys(self, percept: Percept) -> tuple[list[int], set]:
        """explore=local's neighbourhood cells and the keys tried: with local_mission and
        no goal test yet, those with the mission's slots (with mission_tries, a key tried
        under that many missions counts as tried under ``percept``'s too)."""
        if self.config.local_mission and self.goaltest.rule() is None:
            cap = self.config.mission_tries
            if not cap:
                return self._mission_cells, self._mission_seen
            mission = tuple(percept[i - 1] for i in self._mission_only)
            worn = {self._with_mission(k, mission) for k in self._worn}
            return self._mission_cells, self._mission_seen | worn
        return self._local_cells, self._local_seen

    def _with_mission(self, key: tuple, mission: tuple) -> tuple:
        """The mission key of neighbourhood key ``key`` (action first) under ``mission``."""
        values = key[1:]
        return (key[0], *(values[j] if near else mission[j]
                          for near, j in self._mission_layout))

    def _random_action(self) -> str:
        # the paper's: uniform over every action, unsafe ones included (a young model's
        # failure predictions are too often wrong to filter by: it would never learn)
        self.counters["random_actions"] += 1
        return self.actions[int(self.rng.integers(len(self.actions)))]

    def _unknown_action(self, percept: Percept) -> str | None:
        """With probability try_unknown, an action whose predicted outcome in ``percept``
        holds unknown cells and does not pass the failure test (None: not this step, or
        no such action)."""
        if self.rng.random() >= self.config.try_unknown:
            return None
        options = []
        for a, nxt in zip(self.actions, self.model.predict_actions(percept, self.actions)):
            if None in nxt and not (self._has_fail and self.failtest.holds(
                    ["unknown" if x is None else x for x in nxt])):
                options.append(a)
        if not options:
            return None
        self.counters["unknown_actions"] += 1
        return options[int(self.rng.integers(len(options)))]

    def _observe(self, percept: Percept, reward: float) -> bool:
        """Store experience and learn from it; True iff the percept was not the anticipated one."""
        surprised = False
        rebuilt: list[int] = []
        if self.prev is not None:
            t0 = time.perf_counter()
            rebuilt = self._update(percept)
            if self._pending_trace is not None:
                self._pending_trace.update(
                    update_seconds=round(time.perf_counter() - t0, 4),
                    update_nodes=self.model.stats()["learner"].get("nodes", 0))
            surprised = self.anticipated is None or list(self.anticipated) != list(percept)
            if surprised:
                self.counters["surprises"] += 1
                self.queue = []
                self._settled.clear()     # a percept its predictions did not reach
            self.counters["trees_rebuilt"] += len(rebuilt)
            if rebuilt:
                self._forget_search_answers()
        if self.trace is not None and self._pending_trace is not None:
            self._write_trace(percept, rebuilt)
        if self.goal_percept is None and self._moved:
            self.counters["pairs_withheld"] += 1
        elif self.goal_percept is None:
            if reward < 0 and not self._fail_started:
                # the first failure: the failure test's negatives are every percept met
                # so far (the goal test's store), before this one joins it
                self.failtest.seed_negatives(self.goaltest)
                self._fail_started = True
            # store <percept, reward>; re-induce on a false positive, or on a reward the
            # test missed (the first reward included): one bridge call
            if self._observe_pair(self.goaltest, "goal", percept, int(reward > 0)):
                self.counters["goal_inductions"] += 1
                # a goal that is an action taken somewhere (`done` beside the object):
                # is the step before it needed? (a goal that is a state, Fetch's object
                # carried, has no such question: its last step makes the state)
                self._probe_due = (self.config.goal_probe
                                   and self.goaltest.reads_attribute("last_action"))
                self._forget_search_answers()
                self.queue = []
            # an epoch that ends without reward (reinforcement -1: lava) teaches the
            # failure test, induced from the same kind of pairs as the goal test
            if self._fail_started and self._observe_pair(self.failtest, "failure", percept,
                                                         int(reward < 0)):
                self.counters["fail_inductions"] += 1
                self._has_fail = self.failtest.rule() is not None
                self._forget_search_answers()
                self.queue = []
        if self.config.goal_placed and self.goal_percept is None:
            if self.prev is None:          # the episode's first percept: as placed
                place = self.goaltest.mission_reference(percept)
                self._placed = place if isinstance(place, int) else None
            elif self._placed is not None and not self._moved:
                # this pair counted; the next ones count until the object has gone (a
                # carried one is not, "carried" being no count, unless placed_carried)
                place = self.goaltest.mission_reference(percept)
                self._moved = ((isinstance(place, int) and place < self._placed)
                               or (place == "carried" and self.config.placed_carried))
        return surprised

    def _forget_search_answers(self) -> None:
        """The model or a test changed: no earlier search's answer stands."""
        self._failed_plans.clear()
        self._settled.clear()

    def _observe_pair(self, test, what: str, percept: Percept, reward: int) -> bool:
        """``test.observe``; a reward that contradicts a stored pair's stops the agent with
        one InputError naming the test, the epoch and step, and what differed."""
        try:
            return test.observe(percept, reward)
        except InputError as e:
            if not str(e).startswith("contradictory rewards"):
                raise
            meaning = "reached the goal" if what == "goal" else "ended in failure"
            raise InputError(
                f"lead1 agent: the {what} test (epoch {self.epoch}, step "
                f"{self.step_in_epoch}; reward 1 = {meaning}): {e}") from None

    def _update(self, percept: Percept) -> list[int]:
        """Store <previous percept, action, percept>; a percept met before with the same
        action and another successor (a non-deterministic world: moving obstacles) stops
        the agent with one message naming the two transitions' differing cells."""
        from lead1.model.world_model import ContradictionError

        try:
            return self.model.update(self.prev, self.action, percept)
        except ContradictionError as e:
            before = e.old_next                 # the stored successor
            h, w = self.shape
            names = list(self.model.vocabulary.attributes)

            def where(i):
                return f"row {i // w + 1} col {i % w + 1}" if i < h * w else names[i - h * w]

            diff = [f"{where(i)}: {b} then {a}" for i, (b, a) in
                    enumerate(zip(before, percept)) if b != a]
            raise InputError(
                f"lead1 agent: the world is not deterministic (epoch {self.epoch}, step "
                f"{self.step_in_epoch}): action '{self.action}' in a percept met before led "
                f"to another percept than before ({len(diff)} cells differ: "
                f"{'; '.join(diff[:6])}{' ...' if len(diff) > 6 else ''}); LEAD1 learns "
                f"deterministic laws only") from None

    def _write_trace(self, actual: Percept, rebuilt: list[int]):
        rec = self._pending_trace
        predicted = rec.pop("predicted")
        wrong = [i + 1 for i, (p, a) in enumerate(zip(predicted, actual)) if p != a]
        rec.update(predicted=predicted, actual=list(actual), mispredicted_cells=wrong,
                   rebuilt_trees=[c + 1 for c in rebuilt],
                   why=("cells " + ", ".join(map(str, wrong)) + " were mispredicted (or unknown)"
                        if wrong else "prediction right: no tree rebuilt"))
        self.trace.write(json.dumps(rec) + "\n")
        self.trace.flush()                 # whole lines survive an interrupted run
        self._pending_trace = None

    # --- the Agent interface -------------------------------------------------------

    def begin_epoch(self, percept: Percept, start: EpochStart) -> None:
        self._ensure_model(start.shape, start.vocabulary)
        self.actions = tuple(start.actions)
        self._reset_epoch_state()
        self.epoch = start.epoch
        injected = start.given_by == "injection" and start.goal_percept is not None
        self.goal_percept = tuple(start.goal_percept) if injected else None

    def act(self, percept: Percept, reward: float) -> str:
        self._observe(percept, reward)
        new_plan, plan_seconds = None, None
        self._step_searches = []
        if not self.queue:
            t0 = time.perf_counter()
            self.queue = self._plan(percept)
            new_plan, plan_seconds = list(self.queue), round(time.perf_counter() - t0, 4)
        if not self.queue:
            action, was_random = self._random_action(), True
        elif self.rng.random() < self.config.p_rnd:
            action, was_random = self._random_action(), True
            self.queue = []
        elif self.config.try_unknown > 0 and (unknown := self._unknown_action(percept)):
            action, was_random = unknown, True
            self.queue = []
        elif self._probe_due and self.queue_to_goal and len(self.queue) == 2 \
                and self.queue[0] != self.queue[1]:
            # goal_probe: is the plan's step before its last needed?
            action, was_random = self.queue[1], False
            self.queue, self._probe_due = [], False
            self.counters["goal_probes"] += 1
        else:
            action, was_random = self.queue.pop(0), False
        self.anticipated = self.model.predict(percept, action)
        if self.config.explore == "local":
            base = (action, *(percept[i - 1] for i in self._local_cells))
            self._local_seen.add(base)
            if self.config.local_mission:
                self._mission_seen.add((action, *(percept[i - 1] for i in self._mission_cells)))
                if self.config.mission_tries:
                    missions = self._missions_of.setdefault(base, set())
                    missions.add(tuple(percept[i - 1] for i in self._mission_only))
                    if len(missions) >= self.config.mission_tries:
                        self._worn.add(base)
        self.prev, self.action = tuple(percept), action
        self.counters["steps"] += 1
        self.step_in_epoch += 1
        if self.trace is not None:
            self._pending_trace = {"epoch": self.epoch, "step": self.step_in_epoch,
                                   "action": action, "random": was_random,
                                   "new_plan": new_plan, "plan_seconds": plan_seconds,
                                   "searches": self._step_searches,
                                   "plan_left": list(self.queue),
                                   "predicted": list(self.anticipated)}
        return action

    def end_epoch(self, percept: Percept, reward: float, reached: bool) -> None:
        self._observe(percept, reward)
        self.prev = None

    # --- persistence and statistics --------------------------------------------------

    def save(self, path) -> None:
        """Write the learned model (and goal test) as a Prolog model file, and the
        experience it was learned from beside it (``M.pl`` -> ``M.experience.jsonl``), so
        that a run started from it (``--model-in``) keeps refining the same trees."""
        if self.model is None:
            raise InputError("lead1 agent: nothing learned yet, no model to save")
        self.model.save_files(path)   # both whole, or neither

    def stats(self) -> dict:
        out = dict(self.counters)
        out["config"] = asdict(self.config)
        if self.model is not None:
            out["model"] = self.model.stats()
        if self.goaltest is not None:
            out["goal_rule"] = self.goaltest.rule()
        if self.failtest is not None:
            out["fail_rule"] = self.failtest.rule()
        return out

    def close(self) -> None:
        if self.model is not None:
            self.model.clear()
        if self.goaltest is not None:
            self.goaltest.clear()
        if self.failtest is not None:
            self.failtest.clear()


def _check_fits(model_file, model_vocab, env_vocab) -> None:
    """Refuse a model file whose vocabulary cannot describe the env's percepts (other
    attributes, or no action or no label in common: a model of another world), in one
    line, before anything uses it. Labels and actions the model has not met yet are
    fine (it learns them); a view of another size is for resize (a relative law)."""
    def names(xs):
        return ", ".join(map(str, xs)) or "none"

    if tuple(model_vocab.attributes) != tuple(env_vocab.attributes):
        raise InputError(f"{model_file}: the model's percepts end in the attributes "
                         f"[{names(model_vocab.attributes)}], this env's in "
                         f"[{names(env_vocab.attributes)}]: the model does not fit the env")
    for what, mine, env in (("actions", model_vocab.actions, env_vocab.actions),
                            ("labels", model_vocab.labels, env_vocab.labels)):
        if not set(env) & set(mine):
            raise InputError(f"{model_file}: the model knows the {what} [{names(mine)}], "
                             f"none of this env's [{names(env)}]: the model does not fit "
                             f"the env")
