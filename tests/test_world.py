"""Worlds: views (torus, bounded, allocentric), steps, blocking, BFS, random layouts."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lead1.envs.world import (
    ACTIONS, CHAR_TO_LABEL, LABELS, OBSTACLES, World, parse_layout,
    random_layout, render_layout, render_percept, render_world,
)


def lay(text: str):
    return parse_layout(text)


# The paper's Fig. 3 (3x3 torus, egocentric): '-' -> ground, a -> sand, b -> flower,
# c -> tree. The agent's moves (right, then up) land on '-' cells.
FIG3 = {"-": "ground", "a": "sand", "b": "flower", "c": "tree"}


def fig3(cells: str) -> tuple[str, ...]:
    return tuple(FIG3[x] for x in cells.split())


def shifted(percept, shape, dr, dc):
    """The view after the agent moves by (dr, dc) on a torus: every label moves by
    (-dr, -dc), wrapping."""
    h, w = shape
    return tuple(percept[((i + dr) % h) * w + (j + dc) % w]
                 for i in range(h) for j in range(w))


DELTAS = {"up": (-1, 0), "down": (1, 0), "left": (0, -1), "right": (0, 1)}


def test_vocabulary_contract():
    assert LABELS == ("ground", "sand", "flower", "tree", "rock", "water")
    assert OBSTACLES == frozenset({"tree", "rock", "water", "wall"})
    assert ACTIONS == ("up", "down", "left", "right")
    assert CHAR_TO_LABEL["T"] == "tree" and CHAR_TO_LABEL["#"] == "wall"


def test_fig3_first_two_steps():
    o0 = fig3("- a - a - - c b -")
    o1 = fig3("a - - - - a b - c")
    o2 = fig3("b - c a - - - - a")
    world = World([o0[0:3], o0[3:6], o0[6:9]])  # the world as seen from its centre
    pos = (1, 1)
    assert world.percept(pos) == o0
    pos = world.step(pos, "right")
    assert pos == (1, 2)
    assert world.percept(pos) == o1
    pos = world.step(pos, "up")
    assert pos == (0, 2)
    assert world.percept(pos) == o2


WORLD5 = lay("""
. . T . s
. R . . .
s . W W .
. . . R f
T . . . .""")


@pytest.mark.parametrize("action", ACTIONS)
def test_view_shifts_on_every_action(action):
    world = World(WORLD5)
    moved = 0
    for pos in world.passable_cells():
        nxt = world.step(pos, action)
        if nxt == pos:
            continue
        moved += 1
        dr, dc = DELTAS[action]
        assert nxt == ((pos[0] + dr) % 5, (pos[1] + dc) % 5)
        assert world.percept(nxt) == shifted(world.percept(pos), (5, 5), dr, dc)
    assert moved >= 10


def test_centre_shows_own_cell():
    world = World(WORLD5)
    for pos in world.passable_cells():
        assert world.percept(pos)[2 * 5 + 2] == world.label(pos)


def test_blocking_leaves_state_unchanged():
    world = World(WORLD5)
    # (1, 2) has the rock (1, 1) on its left and the water (2, 2) below it
    assert world.step((1, 2), "left") == (1, 2)
    assert world.step((1, 2), "down") == (1, 2)
    assert world.step((1, 2), "right") == (1, 3)
    # every move into any obstacle fails
    for pos in world.passable_cells():
        for a, (dr, dc) in DELTAS.items():
            target = ((pos[0] + dr) % 5, (pos[1] + dc) % 5)
            expect = pos if world.label(target) in OBSTACLES else target
            assert world.step(pos, a) == expect


def test_wrap_around():
    world = World(WORLD5)
    assert world.step((0, 4), "right") == (0, 0)
    assert world.step((0, 0), "left") == (0, 4)
    assert world.step((0, 1), "up") == (4, 1)
    assert world.step((4, 1), "down") == (0, 1)
    # (0, 0) wraps up onto (4, 0), a tree: blocked
    assert world.step((0, 0), "up") == (0, 0)


def test_unknown_action_and_bad_layouts():
    world = World(WORLD5)
    with pytest.raises(ValueError, match="unknown action"):
        world.step((0, 0), "jump")
    with pytest.raises(ValueError, match="row 1"):
        World([("ground", "ground"), ("ground",)])
    with pytest.raises(ValueError, match="unknown label"):
        World([("ground", "lava")])
    with pytest.raises(ValueError, match="topology"):
        World(WORLD5, topology="sphere")


def test_bounded_view_shape_walls_and_edges():
    layout = lay("""
. T s
f . R""")
    world = World(layout, topology="bounded")
    assert world.view_shape == (3, 5)
    # at (0, 0): the world occupies rows 1-2, columns 2-4 of the view; the rest is wall
    expect = tuple(CHAR_TO_LABEL[c] for c in "# # # # # # # . T s # # f . R".split())
    assert world.percept((0, 0)) == expect
    # at (1, 1): the world occupies rows 0-1, columns 1-3
    expect = tuple(CHAR_TO_LABEL[c] for c in "# . T s # # f . R # # # # # #".split())
    assert world.percept((1, 1)) == expect
    # no wrap: moving off the edge fails
    assert world.step((0, 0), "up") == (0, 0)
    assert world.step((0, 0), "left") == (0, 0)
    assert world.step((1, 0), "down") == (1, 0)
    assert world.step((0, 0), "down") == (1, 0)
    # beyond the edge is wall, for the goal predicate too
    assert world.label((-1, 0)) == "wall"
    assert world.next_to((0, 0), "wall") and not world.next_to((0, 0), "rock")


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(2, 6), st.integers(2, 6))
def test_bounded_view_always_holds_the_whole_world(seed, h, w):
    rng = np.random.default_rng(seed)
    world = World(random_layout(rng, (h, w), 0.3), topology="bounded")
    vh, vw = world.view_shape
    assert (vh, vw) == (2 * h - 1, 2 * w - 1)
    for (r, c) in world.passable_cells():
        p = world.percept((r, c))
        assert p[(h - 1) * vw + (w - 1)] == world.label((r, c))  # centre
        top, left = h - 1 - r, w - 1 - c  # the world's (0, 0) in the view
        for i in range(vh):
            for j in range(vw):
                inside = 0 <= i - top < h and 0 <= j - left < w
                want = world.layout[i - top][j - left] if inside else "wall"
                assert p[i * vw + j] == want


def test_allocentric_view_shows_agent():
    world = World(WORLD5, view="allocentric")
    assert world.view_shape == (5, 5)
    p = world.percept((3, 1))
    assert p[3 * 5 + 1] == "agent"
    flat = [lab for row in WORLD5 for lab in row]
    assert [x for i, x in enumerate(p) if i != 16] == [x for i, x in enumerate(flat) if i != 16]
    # a move changes exactly the two cells it leaves and enters
    q = world.percept(world.step((3, 1), "left"))
    assert [i for i in range(25) if p[i] != q[i]] == [15, 16]
    # bounded + allocentric: the same frame, no walls, no wrap
    b = World(WORLD5, topology="bounded", view="allocentric")
    assert b.view_shape == (5, 5) and "wall" not in b.percept((0, 0))
    assert b.step((0, 4), "right") == (0, 4)


def test_percepts_are_cached():
    world = World(WORLD5)
    assert world.percept((0, 0)) is world.percept((0, 0))


def test_next_to_wraps_on_torus():
    world = World(WORLD5)
    # (4, 0) is a tree: (0, 0) is next to it only through the wrap
    assert world.next_to((0, 0), "tree")
    assert world.next_to((4, 4), "tree")  # (4, 4) wraps right onto (4, 0)
    assert not world.next_to((2, 1), "tree")
    assert world.next_to((0, 1), "tree") and world.next_to((0, 3), "tree")
    assert world.goal_states("tree") == [p for p in world.passable_cells()
                                          if world.next_to(p, "tree")]


def test_goal_states_kept_per_label_and_handed_out_as_copies():
    """A fixed world's environment asks for its goal states at every reset: they are
    kept per label, and a caller changing its list changes nothing kept."""
    world = World(WORLD5)
    trees = world.goal_states("tree")
    trees.clear()
    assert world.goal_states("tree") == [p for p in world.passable_cells()
                                          if world.next_to(p, "tree")] != []
    assert world.goal_states("rock") == [p for p in world.passable_cells()
                                          if world.next_to(p, "rock")]


def test_bfs_hand_checked():
    fig = World(lay(""". s .
s . .
T f ."""))
    assert fig.shortest_path_length((1, 1), {(0, 2)}) == 2
    assert fig.shortest_path_length((1, 1), (0, 2)) == 2  # one position
    assert fig.shortest_path_length((1, 1), {(1, 1)}) == 0
    # a corridor: 4 steps bounded, 1 step on a torus (wrap)
    row = lay(". . . . .")
    assert World(row).shortest_path_length((0, 0), {(0, 4)}) == 1
    assert World(row, topology="bounded").shortest_path_length((0, 0), {(0, 4)}) == 4
    # a water wall forces a detour round its end (bounded): (0,0) -> (0,2) is 6 steps
    det = lay("""
. W .
. W .
. . .""")
    w = World(det, topology="bounded")
    assert w.shortest_path_length((0, 0), {(0, 2)}) == 6
    assert w.shortest_path((0, 0), {(0, 2)}) == ["down", "down", "right", "right", "up", "up"]
    # on a torus the wrap goes round the wall: left from (0, 0) lands on (0, 2)
    assert World(det).shortest_path_length((0, 0), {(0, 2)}) == 1
    # the nearest of several goals; an unreachable goal is None
    assert w.shortest_path_length((0, 0), {(0, 2), (2, 1)}) == 3
    boxed = World(lay("""
. R .
R . .
. . ."""), topology="bounded")
    assert boxed.shortest_path_length((1, 1), {(0, 0)}) is None
    assert not boxed.reachable((1, 1), (0, 0)) and boxed.reachable((1, 1), (2, 2))


def test_unsolvable_says_which_part_is_at_fault():
    boxed = World(lay("""
. R .
R . .
. . ."""), topology="bounded")
    # a fixed start and goal, cut off from each other by the rocks
    assert boxed.unsolvable((1, 1), (0, 0)) == (
        "goal", "unreachable goal: [0, 0] cannot be reached from the start [1, 1]")
    assert boxed.unsolvable((1, 1), (2, 2)) is None
    # a random start: every passable cell must reach the goal
    assert boxed.unsolvable(None, (2, 2))[1].startswith(
        "unreachable goal: [2, 2] cannot be reached from passable cell [0, 0]")
    # a goal predicate: the fixed start already next to a rock is the start's fault
    assert boxed.unsolvable((0, 2), None, "rock") == (
        "start", "[0, 2] is already next to a rock (a start is never a goal state)")
    assert boxed.unsolvable((2, 2), None, "rock") is None
    assert boxed.unsolvable(None, None, "water")[1] == (
        "no passable cell is next to a water: the goal is unreachable")
    # random start and goal: every cell must reach every other
    assert boxed.unsolvable(None)[1].startswith(
        "unreachable goal: passable cells [0, 0] and [0, 2] are not connected")
    assert World(lay(". . .")).unsolvable(None) is None


def test_task02_layout_detour():
    """Task 2's fixed start and goal: 3 apart by Manhattan distance, 6 by the true world."""
    from lead1.envs.tasks import load_task

    t = load_task(2)
    w = t.fixed_world()
    path = w.shortest_path(t.start.position, {t.goal.position})
    assert len(path) == 6
    pos = t.start.position
    for a in path:
        nxt = w.step(pos, a)
        assert nxt != pos
        pos = nxt
    assert pos == t.goal.position


def test_ambiguous_cells_detects_repeats():
    assert World(lay(". T . T")).ambiguous_cells() == [((0, 0), (0, 2))]
    assert World(lay(". T . T"), topology="bounded").ambiguous_cells() == []
    assert World(WORLD5).ambiguous_cells() == []


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from([(3, 3), (5, 5), (7, 7), (4, 6)]),
       st.sampled_from([0.0, 0.3, 0.5]))
def test_random_layout_reproducible_and_as_asked(seed, size, fraction):
    a = random_layout(np.random.default_rng(seed), size, fraction)
    b = random_layout(np.random.default_rng(seed), size, fraction)
    assert a == b
    assert (len(a), len(a[0])) == size
    cells = [x for row in a for x in row]
    assert set(cells) <= set(LABELS)
    assert sum(x in OBSTACLES for x in cells) == round(fraction * size[0] * size[1])


def test_random_layout_uses_all_six_labels():
    rng = np.random.default_rng(0)
    seen = set()
    for _ in range(20):
        seen |= {x for row in random_layout(rng, (5, 5), 0.3) for x in row}
    assert seen == set(LABELS)


def test_text_round_trip():
    assert parse_layout(render_layout(WORLD5)) == WORLD5
    w = World(WORLD5)
    text = render_world(w, start=(0, 0), goal=(1, 2))
    assert text.splitlines()[0] == "S . T . s"
    assert text.splitlines()[1] == ". R G . ."
    assert parse_layout(render_percept(w.percept((0, 0)), (5, 5))) == tuple(
        w.percept((0, 0))[i * 5:(i + 1) * 5] for i in range(5))
    with pytest.raises(ValueError, match="unknown label character"):
        parse_layout(". x .")
