"""Python face of the egocentric map's placement (``prolog/egomap.pl``): one call of
``prolog/lead1_api.pl`` a step places a 7 x 7 partial view in the agent's map."""
from __future__ import annotations

from typing import Sequence

from lead1.model import bridge as prolog

_PLACE = "lead1_api:egomap_place(S, Map, Pred, View, Carry, Turn, Solid, R, How)"
_WINDOW = "lead1_api:egomap_window(S, W)"


def place(side: int, old_map: Sequence[str] | None, predicted: Sequence[str | None] | None,
          view: Sequence[str], carrying: str, turn: int | None,
          solid: Sequence[str] = ()) -> dict:
    """The map after the agent's last action, with its new ``view`` placed in it.

    ``side``: S of the S x S map. ``old_map``: its S*S cells before the action, or the
    ``map`` this function returned then (what the agent carried before the action last:
    a change of it is a pick-up or a drop, which does not move the agent); None at an
    epoch's start. ``predicted``: the model's anticipated next map (S*S cells and the
    attribute, None where it has no prediction; None for no prediction at all). ``view``:
    the 49 labels of the 7 x 7 view, farthest row first. ``turn``: quarter turns clockwise
    between the two observations' directions (None: unknown). ``solid``: labels of cells
    the agent cannot step into (a step forward is ruled out while one is ahead). Returns
    ``{"map": [...], "target": [...], "motion": "stay"|"forward"|"left"|"right", "how":
    "first"|"predicted"|"view"|"overruled"}``; ``map`` and ``target`` end with
    ``carrying``.
    """
    if old_map is not None and len(old_map) not in (side * side, side * side + 1):
        raise ValueError(f"egomap: a map of {len(old_map)} values, expected {side * side} "
                         f"cells (and the attribute)")
    pred = [] if predicted is None else ["unknown" if x is None else str(x) for x in predicted]
    if pred and len(pred) != side * side + 1:
        raise ValueError(f"egomap: a prediction of {len(pred)} values, expected "
                         f"{side * side + 1}")
    r = prolog.query_once(_PLACE, {
        "S": side, "Map": [] if old_map is None else [str(x) for x in old_map], "Pred": pred,
        "View": [str(x) for x in view], "Carry": str(carrying),
        "Turn": -1 if turn is None else int(turn) % 4, "Solid": [str(x) for x in solid]})
    res = r["R"]
    return {"map": [str(x) for x in res["map"]], "target": [str(x) for x in res["target"]],
            "motion": str(res["motion"]), "how": str(r["How"])}


def window(side: int) -> list[int]:
    """The 49 cells of MiniGrid's 7 x 7 view in a ``side`` x ``side`` egocentric map (row
    by row, the farthest first; the agent's own cell the map's centre): 1-based map
    indices, 0 beyond the map, as the planner's ``frontier`` takes them."""
    return [int(c) for c in prolog.query_once(_WINDOW, {"S": int(side)})["W"]]
