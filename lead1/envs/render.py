"""Pictures of an epoch: the world beside the agent's view, as an RGB array.

``frame(world, position, goal, goal_states)`` is what ``GridEnv(render_mode="rgb_array")``
renders: on the left the world (each cell its label's colour, the agent a dark disc,
the goal cell framed in gold, the states of a goal predicate dotted in gold), on the right
the agent's view (its percept, the agent's own cell outlined). Episode recordings
(:mod:`lead1.envs.record`) add LEAD1's plan (a white dotted path from the agent) and the view
cells its model mispredicted at that step (framed in red).

Plain numpy: cells are ``CELL`` pixels, with a one-pixel grid line, so a 9x9 world and its
17x17 view make an image of about 330 x 120 pixels, small enough for a GIF in the docs.
"""
from __future__ import annotations

from typing import Iterable, Sequence

import numpy as np

from lead1.envs.world import Percept, Pos, World

#: Pixels per cell side (grid line included).
CELL = 12
#: Pixels between the world and the view, and around both.
GAP = 8

#: Label -> RGB.
COLOURS: dict[str, tuple[int, int, int]] = {
    "ground": (222, 206, 166),
    "sand": (240, 226, 120),
    "flower": (232, 140, 200),
    "tree": (40, 120, 50),
    "rock": (120, 120, 120),
    "water": (60, 110, 210),
    "wall": (30, 30, 30),
    "agent": (200, 40, 40),
}
UNKNOWN = (255, 0, 255)        # a label outside COLOURS (another environment's)
BACKGROUND = (250, 250, 250)
GRIDLINE = (90, 90, 90)
AGENT = (20, 20, 20)
GOAL = (255, 190, 0)
PLAN = (255, 255, 255)
WRONG = (230, 0, 0)


def _grid(labels: Sequence[str], shape: tuple[int, int]) -> np.ndarray:
    """The cells of a label grid, coloured, with grid lines."""
    h, w = shape
    img = np.empty((h * CELL + 1, w * CELL + 1, 3), dtype=np.uint8)
    img[:] = GRIDLINE
    for k, lab in enumerate(labels):
        r, c = divmod(k, w)
        img[r * CELL + 1:(r + 1) * CELL, c * CELL + 1:(c + 1) * CELL] = COLOURS.get(lab, UNKNOWN)
    return img


def _frame_cell(img: np.ndarray, pos: Pos, colour, width: int = 2) -> None:
    r, c = pos
    y0, x0, y1, x1 = r * CELL + 1, c * CELL + 1, (r + 1) * CELL, (c + 1) * CELL
    img[y0:y0 + width, x0:x1] = colour
    img[y1 - width:y1, x0:x1] = colour
    img[y0:y1, x0:x0 + width] = colour
    img[y0:y1, x1 - width:x1] = colour


def _dot(img: np.ndarray, pos: Pos, colour, radius: float) -> None:
    r, c = pos
    cy, cx = r * CELL + CELL / 2, c * CELL + CELL / 2
    ys, xs = np.ogrid[r * CELL + 1:(r + 1) * CELL, c * CELL + 1:(c + 1) * CELL]
    mask = (ys + 0.5 - cy) ** 2 + (xs + 0.5 - cx) ** 2 <= radius ** 2
    img[r * CELL + 1:(r + 1) * CELL, c * CELL + 1:(c + 1) * CELL][mask] = colour


def world_panel(world: World, position: Pos, goal: Pos | None = None,
                goal_states: Iterable[Pos] = (), plan: Iterable[Pos] = ()) -> np.ndarray:
    """The world with the goal (or goal states), the plan's cells and the agent."""
    labels = [lab for row in world.layout for lab in row]
    img = _grid(labels, (world.height, world.width))
    if goal is None:
        for p in goal_states:
            _dot(img, p, GOAL, CELL * 0.18)
    for p in plan:
        if p != position:                 # white on a dark ring: visible on every label
            _dot(img, p, AGENT, CELL * 0.26)
            _dot(img, p, PLAN, CELL * 0.17)
    if goal is not None:
        _frame_cell(img, goal, GOAL)
    _dot(img, position, AGENT, CELL * 0.36)
    return img


def view_panel(percept: Percept, shape: tuple[int, int], centre: Pos | None,
               wrong: Iterable[int] = ()) -> np.ndarray:
    """The agent's view; ``centre`` its own cell (None for an allocentric view, where the
    ``agent`` label shows it), ``wrong`` the 0-based indices of mispredicted cells."""
    img = _grid(percept, shape)
    if centre is not None:
        _frame_cell(img, centre, AGENT, width=1)
    for k in wrong:
        _frame_cell(img, divmod(k, shape[1]), WRONG)
    return img


def side_by_side(panels: Sequence[np.ndarray]) -> np.ndarray:
    """Panels left to right on one background, top-aligned, GAP apart and around."""
    height = max(p.shape[0] for p in panels) + 2 * GAP
    width = sum(p.shape[1] for p in panels) + GAP * (len(panels) + 1)
    img = np.empty((height, width, 3), dtype=np.uint8)
    img[:] = BACKGROUND
    x = GAP
    for p in panels:
        img[GAP:GAP + p.shape[0], x:x + p.shape[1]] = p
        x += p.shape[1] + GAP
    return img


def frame(world: World, position: Pos, goal: Pos | None = None,
          goal_states: Iterable[Pos] = (), plan: Iterable[Pos] = (),
          wrong: Iterable[int] = ()) -> np.ndarray:
    """The world (with agent, goal, plan) beside the agent's view (with mispredicted
    cells): an (height, width, 3) uint8 array."""
    h, w = world.view_shape
    centre = (h // 2, w // 2) if world.view == "egocentric" else None
    return side_by_side([world_panel(world, position, goal, goal_states, plan),
                         view_panel(world.percept(position), (h, w), centre, wrong)])
