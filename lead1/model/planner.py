"""Python face of the planner (``prolog/plan.pl``): one call of ``prolog/lead1_api.pl``
returns a whole plan, over the model's own actions (its vocabulary's, in order)."""
from __future__ import annotations

from lead1.model import bridge as prolog

_PLAN_INJECTED = "lead1_api:plan_to_percept(M, P, G, D, C, R)"
_PLAN_LEARNED = "lead1_api:plan_to_goal(M, P, D, C, R)"
_PLAN_WITH = "lead1_api:plan_learned(M, P, Goal, Fail, U, D, C, R)"
_PLAN_LOCAL = "lead1_api:plan_local(M, P, Cells, Seen, Fail, D, C, R)"


def plan(model: str, percept, goal_percept=None, *, depth: int = 15,
         node_cap: int = 20000, fail: str | None = None, novel: bool | str = False,
         unknown: str = "prune") -> dict:
    """Shortest action sequence from ``percept`` to the goal, by BFS over ``model``.

    ``goal_percept`` given: the injected goal (percept equality); None: the model's
    learned goal test. Returns ``{"status": "found"|"none"|"capped", "actions": [...],
    "nodes": int, "depth": int}``. ``fail``: the goal-test store of a failure test (a
    percept passing it is never planned through); ``novel``: plan instead to the nearest
    percept the model cannot fully predict (exploration; ``"unpredicted"``: to the nearest
    holding cells the model cannot predict, never seen or not); both with no goal percept.
    ``unknown``: "prune" (a predicted percept holding unknown cells is a dead end) or
    "keep" (it is expanded), with no goal percept (``prolog/plan.pl``).
    """
    inputs = {"M": model, "P": list(percept), "D": depth, "C": node_cap}
    if goal_percept is None and (fail is not None or novel or unknown != "prune"):
        inputs.update(Goal=("unpredicted" if novel == "unpredicted" else
                                 "novel" if novel else "learned"), Fail=fail or "none", U=unknown)
        result = prolog.query_once(_PLAN_WITH, inputs)
    elif goal_percept is None:
        result = prolog.query_once(_PLAN_LEARNED, inputs)
    else:
        inputs["G"] = list(goal_percept)
        result = prolog.query_once(_PLAN_INJECTED, inputs)
    return _result(result["R"])


def plan_local(model: str, percept, cells, seen, *, depth: int = 15, node_cap: int = 20000,
               fail: str | None = None) -> dict:
    """Exploration: the shortest action sequence from ``percept`` ending in an action A
    taken in a predicted percept P such that ``(A, *P's values at cells)`` (1-based
    indices) is none of ``seen`` (an action never taken in that neighbourhood), or whose
    predicted outcome holds unknown cells; as :func:`plan`."""
    result = prolog.query_once(_PLAN_LOCAL, {
        "M": model, "P": list(percept), "Cells": list(cells),
        "Seen": [list(k) for k in seen], "Fail": fail or "none", "D": depth, "C": node_cap})
    return _result(result["R"])


def _result(r) -> dict:
    return {"status": str(r["status"]), "actions": [str(a) for a in r["actions"]],
            "nodes": int(r["nodes"]), "depth": int(r["depth"])}
