"""LEAD1 on a partial view: the agent that builds its own egocentric map.

    lead1 run --env MiniGrid-DoorKey-5x5-v0 --view native --epochs 100

:class:`EgoMapAgent` receives MiniGrid's own observation as a percept
(:mod:`lead1.envs.minigrid_native`: the 7 x 7 view, ``carrying``, ``direction``) and gives
the LEAD1 agent (:class:`lead1.agents.lead1.Lead1Agent`, unchanged in everything else)
an S x S egocentric map instead: the agent at its centre facing up, ``unseen`` where it
never looked, cells out of view as last seen, then ``carrying``. After each action the new
view is placed in the map by one bridge call (:func:`lead1.model.egomap.place`, the logic
in ``prolog/egomap.pl``): the motion the action made (stay, a quarter turn, a step
forward) is the one the model's own anticipated map singles out, the one the LEAD1 agent
computed when it chose the action; where the model cannot say, the one the new view
(and the observed change of direction) agrees with.

The learner, the goal and failure tests and the planner work on the map as on the full
view's percept. What the model learns from a step is the map's *target*: the moved map
with the view written only over cells it already knew, so that a cell seen for the first
time is a discovery, not a law (the laws predict the world's dynamics, not what lies
behind a wall). The agent still replans when it sees something new: its percept (the map
with everything the view showed) differs from what it anticipated. A plan into ``unseen``
cells is exploration: the model cannot predict what stepping there does, the planner's
exploration (``explore=local``) heads for such a step, and the view reveals it on the way.

Assumptions (docs/minigrid.md#the-native-view): a deterministic world, changed only by the
agent and only in the cell ahead of it; the agent moves by the four rigid motions (which
action makes which one is its model's to learn), never into a wall or a closed door. A
transition that contradicts one stored before (a view placed wrongly once) is dropped and
counted (``map_contradictions``), not fatal as it is on a full view; so is a reward that
contradicts one stored for the same map (``reward_contradictions``: the map shows only
what the agent has looked at, MemoryS7's cue among it or not).
"""
from __future__ import annotations

from lead1.agents.base import Agent, EpochStart, Percept
from lead1.agents.lead1 import Lead1Agent, Lead1Config
from lead1.errors import InputError
from lead1.envs.minigrid_native import UNSEEN, hides_behind
from lead1.model.egomap import window
from lead1.model.goal_test import CONTRADICTION
from lead1.model.vocabulary import Vocabulary

#: the view side of MiniGrid's observation
VIEW_CELLS = 49


class _MapLead1(Lead1Agent):
    """LEAD1 learning from the map's targets instead of its percepts."""

    target: Percept | None = None

    def _update(self, percept):
        try:
            return super()._update(self.target if self.target is not None else percept)
        except InputError as e:
            if "not deterministic" not in str(e):
                raise
            self.counters["map_contradictions"] = self.counters.get("map_contradictions",
                                                                    0) + 1
            return []

    def _write_trace(self, actual, rebuilt):
        # The model learns the map's target, where a cell seen for the first time stays
        # `unseen` (a discovery, not a misprediction): the prediction is judged against
        # it (`actual`), and the map as the agent then holds it is written beside (`map`)
        if self.target is not None and self._pending_trace is not None:
            self._pending_trace["map"] = list(actual)
            actual = self.target
        super()._write_trace(actual, rebuilt)

    def _observe_pair(self, test, what, percept, reward):
        # The map shows only what the agent has looked at: a reward that contradicts a
        # stored one can come from a cue it has not seen this episode (MemoryS7: the
        # start room's object, behind the agent at the start), not a world other than
        # assumed, so the pair is dropped and counted rather than fatal
        try:
            return test.observe(percept, reward)
        except InputError as e:
            if not str(e).startswith(CONTRADICTION):
                raise
            self.counters["reward_contradictions"] = self.counters.get(
                "reward_contradictions", 0) + 1
            return False


class EgoMapAgent(Agent):
    """LEAD1 on a native MiniGrid view, through the egocentric map it builds itself.

    Parameters are the LEAD1 agent's (:class:`lead1.agents.lead1.Lead1Config`); the map's
    side comes with the percepts' vocabulary
    (:class:`lead1.envs.minigrid_native.NativeVocabulary`'s ``map_size``).
    """

    name = "lead1"
    Params = Lead1Config

    def __init__(self, task, rng, *, model_in=None, trace=None, map_size: int = 0,
                 **params):
        self.inner = _MapLead1(task, rng, model_in=model_in, trace=trace, **params)
        self.config = self.inner.config
        self._map_size = int(map_size)
        self.side = 0
        self._solid: tuple[str, ...] = ()    # labels no step enters (walls, closed doors)
        self.map: list[str] | None = None
        self._dir: str | None = None
        self._moved = False                 # an action was taken since the last view
        self._vocab: Vocabulary | None = None
        self.map_counters = {"first": 0, "predicted": 0, "view": 0, "overruled": 0}

    @property
    def plan_seconds(self) -> list[float]:
        return self.inner.plan_seconds

    def _map_vocabulary(self, v) -> Vocabulary:
        side = self._map_size or getattr(v, "map_size", 0)
        if not side:
            raise InputError("lead1 agent on a native view: the map's size is unknown "
                             "(give map_size)")
        if v.grid_cells != VIEW_CELLS or "direction" not in v.attributes:
            raise InputError("lead1 agent with a map: expects MiniGrid's 7x7 native view "
                             "(--view native)")
        self.side = side
        labels = tuple(lab for lab in v.labels if lab not in ("east", "south", "west",
                                                              "north"))
        # walls and closed doors: they hide what lies behind them, and no step enters them
        self._solid = tuple(lab for lab in labels if hides_behind(lab))
        self.inner.frontier_spec = (UNSEEN, self._solid, window(side),
                                    self.inner.config.frontier_min)
        self.inner.on_map = True
        return Vocabulary((side, side), v.actions, labels, ("carrying",), False)

    def _place(self, percept: Percept) -> None:
        """Place the view ``percept`` in the map (one bridge call)."""
        from lead1.model.egomap import place
        from lead1.envs.minigrid_native import DIRECTION_NAMES

        view, carrying, direction = percept[:VIEW_CELLS], percept[-2], percept[-1]
        turn = None
        if self.map is not None and self._dir is not None:
            turn = DIRECTION_NAMES.index(direction) - DIRECTION_NAMES.index(self._dir)
        pred = self.inner.anticipated if self.map is not None else None
        r = place(self.side, self.map, pred, view, carrying, turn, self._solid)
        self.map_counters[r["how"]] += 1
        self.map = r["map"]                 # with what the agent carries: see place()
        self._dir = direction
        self.inner.target = tuple(r["target"])
        self._percept = tuple(r["map"])

    def begin_epoch(self, percept: Percept, start: EpochStart) -> None:
        if self._vocab is None:
            self._vocab = self._map_vocabulary(start.vocabulary)
        self.map, self._dir, self._moved = None, None, False
        self._place(percept)
        self.inner.begin_epoch(self._percept, EpochStart(
            None, "reinforcement", self._vocab.shape, start.epoch, start.actions,
            self._vocab))

    def act(self, percept: Percept, reward: float) -> str:
        if self._moved:
            self._place(percept)
        self._moved = True
        return self.inner.act(self._percept, reward)

    def end_epoch(self, percept: Percept, reward: float, reached: bool) -> None:
        if self._moved:
            self._place(percept)
        self._moved = False
        self.inner.end_epoch(self._percept, reward, reached)

    def save(self, path) -> None:
        self.inner.save(path)

    def stats(self) -> dict:
        out = self.inner.stats()
        out["map"] = dict(self.map_counters, side=self.side)
        return out

    def close(self) -> None:
        self.inner.close()
