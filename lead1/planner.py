"""Python face of the planner (``prolog/plan.pl``): one bridge call returns a whole plan."""
from __future__ import annotations

from lead1 import prolog

_PLAN_INJECTED = ("plan:plan(M, P, percept(G), [depth(D), node_cap(C)], R)")
_PLAN_LEARNED = ("plan:plan(M, P, learned, [depth(D), node_cap(C)], R)")


def plan(model: str, percept, goal_percept=None, *, depth: int = 15,
         node_cap: int = 20000) -> dict:
    """Shortest action sequence from ``percept`` to the goal, by BFS over ``model``.

    ``goal_percept`` given: the injected goal (percept equality); None: the model's
    learned goal test. Returns ``{"status": "found"|"none"|"capped", "actions": [...],
    "nodes": int, "depth": int}``.
    """
    inputs = {"M": model, "P": list(percept), "D": depth, "C": node_cap}
    if goal_percept is None:
        result = prolog.query_once(_PLAN_LEARNED, inputs)
    else:
        inputs["G"] = list(goal_percept)
        result = prolog.query_once(_PLAN_INJECTED, inputs)
    r = result["R"]
    return {"status": str(r["status"]), "actions": [str(a) for a in r["actions"]],
            "nodes": int(r["nodes"]), "depth": int(r["depth"])}
