"""The goal test learned by constructive induction (SPEC section 5), Python face.

The pairs, the features and the rule live in Prolog (``prolog/goal.pl``, module ``goal``);
this class is a thin handle on one model's part of that store, one bridge call a method,
constant query strings. The rule is kept across worlds until :meth:`GoalTest.clear`.

    gt = GoalTest("m", (5, 5))
    gt.add(percept, 0)          # True: a new pair
    gt.add(goal_percept, 1)
    gt.induce()                 # True: there is a goal test now
    gt.rule()                   # 'goal(P) :- near(P, tree, 1).'
    gt.holds(percept)           # False
"""
from __future__ import annotations

from collections.abc import Sequence

from lead1 import prolog
from lead1.errors import InputError

_SHAPE = "goal:goal_shape(M, H, W)"
_ADD = "goal:add_goal_pair(M, P, R, New)"
_OBSERVE = "goal:observe_goal_pair(M, P, R, New, Induced)"
_INDUCE = "goal:induce_goal(M, Found)"
_HOLDS = "goal:goal_holds(M, P)"
_RULE = "( goal:goal_rule(M, S) -> true ; S = @(none) )"
_CLEAR = "goal:clear_goal(M)"
_COUNT = "goal:goal_pair_count(M, P, N)"


class GoalTest:
    """The induced goal test of the model named ``model_name`` for views of ``shape`` (H, W).

    Creating one sets the view shape of the model's goal part; stored pairs and the rule
    stay (they mean the same in a view of another size: features are relations to the
    agent's cell).
    """

    def __init__(self, model_name: str, shape: tuple[int, int]):
        if not isinstance(model_name, str) or not model_name:
            raise InputError(f"goal test: field 'model_name': expected a non-empty string, "
                             f"got {model_name!r}")
        try:
            h, w = (int(shape[0]), int(shape[1]))
            ok = len(shape) == 2 and h > 0 and w > 0
        except (TypeError, ValueError, IndexError):
            ok = False
        if not ok:
            raise InputError(f"goal test: field 'shape': expected (rows, columns) of positive "
                             f"integers, got {shape!r}")
        self.model = model_name
        self.shape = (h, w)
        prolog.query_once(_SHAPE, {"M": model_name, "H": h, "W": w})

    def _percept(self, percept: Sequence[str], what: str) -> list[str]:
        cells = list(percept)
        h, w = self.shape
        if len(cells) != h * w:
            raise InputError(f"goal test: field '{what}': a percept of a {h} x {w} view has "
                             f"{h * w} cells, got {len(cells)}")
        for c in cells:
            if not isinstance(c, str) or not c:
                raise InputError(f"goal test: field '{what}': a percept cell must be a label "
                                 f"name, got {c!r}")
        return cells

    def add(self, percept: Sequence[str], reward) -> bool:
        """Store the pair <percept, reward> (reward 0 or 1); True iff it is new.

        A percept stored before with the other reward raises PrologError naming it.
        """
        if isinstance(reward, bool) or reward not in (0, 1):
            raise InputError(f"goal test: field 'reward': expected 0 or 1, got {reward!r}")
        cells = self._percept(percept, "percept")
        r = prolog.query_once(_ADD, {"M": self.model, "P": cells, "R": int(reward)})
        return r["New"] == "true"

    def observe(self, percept: Sequence[str], reward) -> bool:
        """What the agent does each step, in one bridge call: :meth:`add` the pair, then
        :meth:`induce` if the current test disagrees with ``reward`` on ``percept`` (it
        passes without reward: a false positive; or it fails, or there is no test yet, on a
        rewarded percept). True iff the test was re-induced."""
        if isinstance(reward, bool) or reward not in (0, 1):
            raise InputError(f"goal test: field 'reward': expected 0 or 1, got {reward!r}")
        cells = self._percept(percept, "percept")
        r = prolog.query_once(_OBSERVE, {"M": self.model, "P": cells, "R": int(reward)})
        return r["Induced"] == "true"

    def induce(self) -> bool:
        """Learn the goal test from every stored pair; True iff there is one now."""
        return prolog.query_once(_INDUCE, {"M": self.model})["Found"] == "true"

    def holds(self, percept: Sequence[str]) -> bool:
        """True iff ``percept`` passes the goal test (False when there is none)."""
        return prolog.query_bool(_HOLDS, {"M": self.model, "P": list(percept)})

    def rule(self) -> str | None:
        """The goal test as Prolog text (one clause a disjunct), or None if there is none."""
        return prolog.query_once(_RULE, {"M": self.model})["S"]

    def counts(self) -> tuple[int, int]:
        """(rewarded, unrewarded) stored percepts."""
        r = prolog.query_once(_COUNT, {"M": self.model})
        return r["P"], r["N"]

    def clear(self) -> None:
        """Forget every pair and the rule."""
        prolog.query_once(_CLEAR, {"M": self.model})
