"""Agent-centred, rotated views of MiniGrid-style grid worlds, as LEAD1 percepts.

A MiniGrid world is a grid of W columns (x) and H rows (y), the agent at (x, y) facing one
of four directions (0 right, 1 down, 2 left, 3 up, MiniGrid's numbering) and maybe
carrying an object. The view LEAD1 learns from is egocentric and rotated: an S x S grid,
S = 2 * max(H, W) - 1 ((2H-1) x (2W-1) for the square worlds), the agent at its centre
facing up, so that the whole world is in view wherever the agent stands and however it
turns. Cells beyond the world's grid are ``outside``; the centre cell shows what lies under
the agent (``empty``, or the ``goal``, ``lava`` or open door it stands on). The percept is
the view row by row, then one attribute, ``carrying``: the label of the object carried or
``nothing``.

Labels name an object's type, colour and state: ``empty``, ``wall``, ``floor``, ``goal``,
``lava``, ``key_red``, ``ball_blue``, ``box_green``, ``door_yellow_locked``,
``door_yellow_closed``, ``door_yellow_open``.

The conversion (:func:`egocentric_view`, :func:`percept`) is pure and needs nothing of
MiniGrid: a world is given as rows of labels. :func:`minigrid_percept` reads a MiniGrid
environment (duck-typed: ``grid.get``, ``agent_pos``, ``agent_dir``, ``carrying``), so
this module imports no MiniGrid either.
"""
from __future__ import annotations

from typing import Sequence

#: beyond the world's grid
OUTSIDE = "outside"
#: the ``carrying`` attribute when the agent carries nothing
NOTHING = "nothing"
#: the one attribute of a MiniGrid percept
ATTRIBUTES: tuple[str, ...] = ("carrying",)
#: MiniGrid's actions, in its order (``done`` left out: it changes nothing)
ACTIONS: tuple[str, ...] = ("left", "right", "forward", "pickup", "drop", "toggle")
#: (dx, dy) of the four directions, MiniGrid's numbering: right, down, left, up
DIRECTIONS: tuple[tuple[int, int], ...] = ((1, 0), (0, 1), (-1, 0), (0, -1))


def object_label(obj) -> str:
    """The label of a MiniGrid world object (None: ``empty``): type, colour and state."""
    if obj is None:
        return "empty"
    kind = obj.type
    if kind == "door":
        state = "open" if obj.is_open else "locked" if obj.is_locked else "closed"
        return f"door_{obj.color}_{state}"
    if kind in ("key", "ball", "box"):
        return f"{kind}_{obj.color}"
    return str(kind)


def view_size(height: int, width: int) -> int:
    """S: the side of the square egocentric view of an H x W world."""
    return 2 * max(height, width) - 1


def egocentric_view(grid: Sequence[Sequence[str]], agent: tuple[int, int],
                    direction: int) -> list[list[str]]:
    """The S x S view of ``grid`` (rows of labels, ``grid[y][x]``) from the agent at
    ``agent`` = (x, y) facing ``direction``, rotated so that the agent faces up.

    View cell (row r, column c) lies ``S//2 - r`` cells ahead of the agent and
    ``c - S//2`` cells to its right.
    """
    h, w = len(grid), len(grid[0])
    s = view_size(h, w)
    half = s // 2
    ax, ay = agent
    fx, fy = DIRECTIONS[direction]
    rx, ry = -fy, fx                    # the agent's right
    view = []
    for r in range(s):
        ahead = half - r
        row = []
        for c in range(s):
            right = c - half
            x = ax + ahead * fx + right * rx
            y = ay + ahead * fy + right * ry
            row.append(grid[y][x] if 0 <= x < w and 0 <= y < h else OUTSIDE)
        view.append(row)
    return view


def percept(grid: Sequence[Sequence[str]], agent: tuple[int, int], direction: int,
            carrying: str = NOTHING) -> tuple[str, ...]:
    """The LEAD1 percept: the egocentric view row by row, then ``carrying``."""
    cells = [lab for row in egocentric_view(grid, agent, direction) for lab in row]
    return tuple(cells) + (carrying,)


def minigrid_percept(env) -> tuple[str, ...]:
    """The percept of a MiniGrid environment's current state (``env.unwrapped`` is used)."""
    u = getattr(env, "unwrapped", env)
    grid = [[object_label(u.grid.get(x, y)) for x in range(u.grid.width)]
            for y in range(u.grid.height)]
    x, y = (int(v) for v in u.agent_pos)
    carrying = object_label(u.carrying) if u.carrying is not None else NOTHING
    return percept(grid, (x, y), int(u.agent_dir), carrying)


def minigrid_shape(env) -> tuple[int, int]:
    """(S, S): the view shape of a MiniGrid environment's percepts."""
    u = getattr(env, "unwrapped", env)
    s = view_size(u.grid.height, u.grid.width)
    return (s, s)
