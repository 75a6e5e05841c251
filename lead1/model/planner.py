"""Python face of the planner (``prolog/plan.pl``): one call of ``prolog/lead1_api.pl``
(``plan/4``, its options one dict) returns a whole plan, over the model's own actions
(its vocabulary's, in order)."""
from __future__ import annotations

from lead1.model import bridge as prolog

_PLAN = "lead1_api:plan(M, P, Opts, R)"

#: what a plan searches for besides an injected percept or the learned goal test: the
#: exploration extensions (docs/minigrid.md)
EXPLORE_GOALS = ("novel", "unpredicted", "local")


def plan(model: str, percept, goal_percept=None, *, depth: int = 15,
         node_cap: int | str = 20000, node_per_depth: int | None = None,
         fail: str | None = None, explore: str | None = None, local=None,
         unknown: str = "prune", heuristic: str = "none", states: str = "whole",
         merge_movable: str = "none", frontier=None, relate=None,
         merge_unread: bool = False) -> dict:
    """Shortest action sequence from ``percept`` to the goal, by search over ``model``.

    The goal: ``goal_percept`` given, the injected goal (percept equality); else the
    model's learned goal test, or with ``explore`` an experience the model lacks
    (``"local"`` whether or not a goal percept is given):
    ``"novel"`` (the nearest percept never been in or not fully predicted),
    ``"unpredicted"`` (the nearest not fully predicted) or ``"local"`` (the nearest
    action never taken in a neighbourhood: ``local = (cells, seen)``, 1-based cell
    indices and the ``(action, *values)`` tuples taken; with ``frontier = (unseen,
    opaque, window, least)``, an egocentric map's, also the nearest state whose next
    view would show at least ``least`` cells never seen, by MiniGrid's own visibility
    rule over the map: ``window`` the view's 49 cells as map indices, ``opaque`` the
    labels that hide what lies behind them). ``node_cap``: most nodes
    expanded, or ``"auto"``: at most ``node_per_depth`` x (D + 1) nodes by the end of
    depth D. ``fail``: the goal-test store of a failure test (a percept passing it is
    never planned through). ``unknown``: "prune" (a predicted percept holding unknown
    cells is a dead end) or "keep" (it is expanded). ``heuristic``: "none"
    (breadth-first) or "distance" (with a learned goal test: best-first on length plus
    the goal test's distance bound; ``prolog/plan.pl``). ``states``: "whole" (a search
    state is the whole percept) or "view" (in an egocentric view, a pose over the start
    percept and the cells that differ from it: the same plans, successors costing the
    cells the laws compute specially; ``prolog/plan_view.pl``). ``merge_movable``: with
    ``explore="local"`` and whole states, "none", "always" (two states that differ only
    where an object put down lies beyond the neighbourhood's cells are one: a plan
    found is one the model predicts, not always the shortest; a search that finds none
    is not exhausted) or "on_cap" (so only in a second search where the node cap
    stopped the first; ``prolog/plan.pl``, "Merged states"; states merge also where a
    label an action changed in place, a door opened or closed, lies beyond the
    neighbourhood, and where attributes nothing reads differ). ``relate``: with
    ``explore="local"``, a list of cells among ``cells`` (the ring): the mission's slots
    among ``cells`` are read as which of the mission's objects each other cell holds,
    and the ring's labels as the objects they hold together (``goal:mission_key/3``),
    so an action tried facing the mission's door counts as tried facing any mission's
    door.
    ``merge_unread``: with the learned goal test, two states that differ only in
    attributes nothing reads (no law of another cell, no term of the goal or failure
    test) are one: exact, the same plan lengths in fewer nodes.

    Returns ``{"status": "found"|"none"|"capped"|"memory", "actions": [...], "nodes":
    int, "depth": int, "exhausted": bool, "merged": bool}``: ``memory``, the search's states outgrew
    Prolog's stack before the node cap (given up as a capped search is; ``nodes`` -1);
    ``exhausted``, the status is ``none`` and the depth limit cut no path short: every
    percept the model predicts from ``percept`` was searched, so none of them leads to
    the goal either; ``merged``, the result is a search's whose states were merged.
    """
    opts: dict = {"depth": depth, "node_cap": node_cap, "unknown": unknown,
                  "fail": fail or "none", "heuristic": heuristic, "states": states,
                  "merge_unread": bool(merge_unread)}
    if node_cap == "auto":
        if not node_per_depth:
            raise ValueError("node_cap='auto' needs node_per_depth")
        opts["node_per_depth"] = int(node_per_depth)
    if explore == "local":
        cells, seen = local
        opts.update(goal="local", cells=list(cells), seen=[list(k) for k in seen],
                    merge_movable=merge_movable)
        if relate is not None:
            opts["relate"] = [int(i) for i in relate]
        if frontier is not None:
            unseen, opaque, window, least = frontier
            opts["frontier"] = [unseen, list(opaque), [int(w) for w in window], int(least)]
    elif goal_percept is not None:
        opts.update(goal="percept", goal_percept=list(goal_percept))
    elif explore is not None:
        if explore not in EXPLORE_GOALS:
            raise ValueError(f"explore: expected one of {EXPLORE_GOALS}, got {explore!r}")
        opts["goal"] = explore
    else:
        opts["goal"] = "learned"
    r = prolog.query_once(_PLAN, {"M": model, "P": list(percept), "Opts": opts})["R"]
    return {"status": str(r["status"]), "actions": [str(a) for a in r["actions"]],
            "nodes": int(r["nodes"]), "depth": int(r["depth"]),
            "exhausted": r["exhausted"] is True or r["exhausted"] == "true",
            "merged": r["merged"] is True or r["merged"] == "true"}
