"""The goal test learned by constructive induction (docs/reconstruction.md#the-goal-test),
Python face.

The pairs, the features and the rule live in Prolog (``prolog/goal.pl``, module ``goal``);
this class is a thin handle on one model's part of that store, one call of
``prolog/lead1_api.pl`` a method, constant query strings. The rule is kept across worlds until :meth:`GoalTest.clear`.

    gt = GoalTest("m", (5, 5))   # or a Vocabulary
    gt.add(percept, 0)          # True: a new pair
    gt.add(goal_percept, 1)
    gt.induce()                 # True: there is a goal test now
    gt.rule()                   # 'goal(P) :- near(P, tree, 1).'
    gt.holds(percept)           # False
"""
from __future__ import annotations

from collections.abc import Sequence

from lead1.model import bridge as prolog
from lead1.errors import InputError, PrologError
from lead1.model.vocabulary import Vocabulary

_VOCABULARY = "lead1_api:goal_vocabulary(M, H, W, Actions, Labels, Attributes, Wraps)"
_SHAPE = "lead1_api:goal_shape(M, H, W)"
_OPTIONS = "lead1_api:goal_options(M, Opts)"
#: how an induction bounds the distance literals it finds (prolog/goal.pl, step 5)
BOUNDS = ("first", "widest", "narrowest")
_ADD = "lead1_api:goal_add(M, P, R, New)"
_OBSERVE = "lead1_api:goal_observe(M, P, R, New, Induced)"
_INDUCE = "lead1_api:goal_induce(M, Found)"
_HOLDS = "lead1_api:goal_holds(M, P)"
_RULE = "lead1_api:goal_rule(M, S)"
_READS = "lead1_api:goal_reads_attribute(M, Name, Reads)"
_REFERENCE = "lead1_api:goal_mission_reference(M, P, Place)"
_CLEAR = "lead1_api:goal_clear(M)"
_COUNT = "lead1_api:goal_counts(M, P, N)"
_SEED = "lead1_api:goal_seed_negatives(From, To)"
#: how prolog/goal.pl begins the message of a reward that contradicts a stored one
CONTRADICTION = "contradictory rewards: "


def _store(query: str, inputs: dict) -> dict:
    """Run an add/observe query; a reward contradicting a stored pair's becomes one
    InputError with goal.pl's message (in labels: what the test reads, what differs)."""
    try:
        return prolog.query_once(query, inputs)
    except PrologError as e:
        text = str(e)
        if CONTRADICTION not in text:
            raise
        raise InputError(text[text.index(CONTRADICTION):]) from None


class GoalTest:
    """The induced goal test of the model named ``model_name`` over ``vocabulary``: a
    :class:`~lead1.model.vocabulary.Vocabulary`, or a view shape (H, W).

    Creating one sets the model's vocabulary (a plain shape changes only the view shape
    of the model's vocabulary, the paper's if it has none); stored pairs and the rule
    stay (they mean the same in a view of another size: features are relations to the
    agent's cell). The features look at the grid cells only, not at attributes, unless
    the vocabulary has mission attributes (``mission_*``, :mod:`lead1.envs.missions`):
    then at every attribute too, and at relations between the mission and the labels
    (``prolog/goal.pl``, ``docs/minigrid.md#missions``).

    ``bounds``: how each induction bounds the distance literals it finds: ``"first"``
    (the paper's: as found, the first in the preference order), ``"widest"`` (as wide
    as the unrewarded percepts allow: for a goal test) or ``"narrowest"`` (as narrow as
    the rewarded ones allow: for a failure test, which plans never pass through).

    ``twins``: whether each percept stored has twin features too, ``twin(P, DR, DC)``:
    the label of the cell at offset (DR, DC) is held by exactly one other grid cell
    (``prolog/goal.pl``, "Twin features"): what relates the object ahead to the one of
    its kind seen elsewhere (MiniGrid's Memory envs, ``docs/minigrid.md``).
    """

    def __init__(self, model_name: str, vocabulary, bounds: str = "first",
                 twins: bool = False):
        if not isinstance(model_name, str) or not model_name:
            raise InputError(f"goal test: field 'model_name': expected a non-empty string, "
                             f"got {model_name!r}")
        if bounds not in BOUNDS:
            raise InputError(f"goal test: field 'bounds': expected one of {', '.join(BOUNDS)}, "
                             f"got {bounds!r}")
        self.model = model_name
        prolog.query_once(_OPTIONS, {"M": model_name,
                                     "Opts": {"bounds": bounds, "twins": bool(twins)}})
        if isinstance(vocabulary, Vocabulary):
            v = vocabulary
            self.shape = v.shape
            self.attributes = v.attributes
            prolog.query_once(_VOCABULARY, {"M": model_name, "H": v.shape[0], "W": v.shape[1],
                                            "Actions": list(v.actions), "Labels": list(v.labels),
                                            "Attributes": list(v.attributes),
                                            "Wraps": bool(v.wraps)})
            return
        shape = vocabulary
        try:
            h, w = (int(shape[0]), int(shape[1]))
            ok = len(shape) == 2 and h > 0 and w > 0
        except (TypeError, ValueError, IndexError):
            ok = False
        if not ok:
            raise InputError(f"goal test: field 'shape': expected (rows, columns) of positive "
                             f"integers, got {shape!r}")
        self.shape = (h, w)
        self.attributes = ()
        prolog.query_once(_SHAPE, {"M": model_name, "H": h, "W": w})

    def _percept(self, percept: Sequence[str], what: str) -> list[str]:
        cells = list(percept)
        h, w = self.shape
        n = h * w + len(self.attributes)
        if len(cells) != n:
            k = len(self.attributes)
            extra = f" and {k} attribute{'s' if k > 1 else ''}" if k else ""
            raise InputError(f"goal test: field '{what}': a percept of a {h} x {w} view{extra} "
                             f"has {n} values, got {len(cells)}")
        for c in cells:
            if not isinstance(c, str) or not c:
                raise InputError(f"goal test: field '{what}': a percept cell must be a label "
                                 f"name, got {c!r}")
        return cells

    def add(self, percept: Sequence[str], reward) -> bool:
        """Store the pair <percept, reward> (reward 0 or 1); True iff it is new.

        A percept stored before with the other reward (as far as the test reads it: the
        grid, and for a model with mission attributes the attributes too) raises one
        InputError beginning "contradictory rewards: " that says, in labels, what the
        test reads and how the two percepts differ outside it.
        """
        if isinstance(reward, bool) or reward not in (0, 1):
            raise InputError(f"goal test: field 'reward': expected 0 or 1, got {reward!r}")
        cells = self._percept(percept, "percept")
        r = _store(_ADD, {"M": self.model, "P": cells, "R": int(reward)})
        return r["New"]

    def observe(self, percept: Sequence[str], reward) -> bool:
        """What the agent does each step, in one bridge call: :meth:`add` the pair, then
        :meth:`induce` if the current test disagrees with ``reward`` on ``percept`` (it
        passes without reward: a false positive; or it fails, or there is no test yet, on a
        rewarded percept). True iff the test was re-induced."""
        if isinstance(reward, bool) or reward not in (0, 1):
            raise InputError(f"goal test: field 'reward': expected 0 or 1, got {reward!r}")
        cells = self._percept(percept, "percept")
        r = _store(_OBSERVE, {"M": self.model, "P": cells, "R": int(reward)})
        return r["Induced"]

    def induce(self) -> bool:
        """Learn the goal test from every stored pair; True iff there is one now."""
        return prolog.query_once(_INDUCE, {"M": self.model})["Found"]

    def holds(self, percept: Sequence[str]) -> bool:
        """True iff ``percept`` passes the goal test (False when there is none)."""
        return prolog.query_bool(_HOLDS, {"M": self.model, "P": list(percept)})

    def rule(self) -> str | None:
        """The goal test as Prolog text (one clause a disjunct), or None if there is none."""
        return prolog.query_once(_RULE, {"M": self.model})["S"]

    def reads_attribute(self, name: str) -> bool:
        """True iff some term of the goal test reads attribute ``name``
        (``attr(P, last_action, done)``, or its negation); False without a goal test."""
        return prolog.query_once(_READS, {"M": self.model, "Name": name})["Reads"]

    def mission_reference(self, percept: Sequence[str]) -> int | str | None:
        """Where ``percept`` has the object a mission's reward is placed by (the second
        the mission names, else the first; ``prolog/goal.pl``, ``mission_reference/3``):
        ``"carried"`` if the agent holds it, else the number of grid cells holding it;
        None where the percept has no mission slots or the mission names no object."""
        cells = self._percept(percept, "percept")
        return prolog.query_once(_REFERENCE, {"M": self.model, "P": cells})["Place"]

    def counts(self) -> tuple[int, int]:
        """(rewarded, unrewarded) stored percepts."""
        r = prolog.query_once(_COUNT, {"M": self.model})
        return r["P"], r["N"]

    def seed_negatives(self, other: "GoalTest") -> None:
        """Replace this test's pairs by ``other``'s percepts, each unrewarded (the rule is
        gone): how a failure test starts at the first failure, from the goal test's store
        of every percept met so far."""
        prolog.query_once(_SEED, {"From": other.model, "To": self.model})

    def clear(self) -> None:
        """Forget every pair and the rule."""
        prolog.query_once(_CLEAR, {"M": self.model})
