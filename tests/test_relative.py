"""Search `relative` on egocentric, rotated views: laws shared by cells, rotations about the
agent, and their transfer across view sizes (prolog/learner/tree_relative.pl)."""
from __future__ import annotations

import re

import numpy as np

from conftest import plain_next
from lead1.envs.minigrid_view import ACTIONS, ATTRIBUTES, DIRECTIONS, NOTHING, percept
from lead1.model.world_model import WorldModel
from lead1.model.vocabulary import Vocabulary


def _rooms(rng, size):
    """A walled size x size world with a random inner wall (with a gap) and a goal."""
    g = [["wall" if x in (0, size - 1) or y in (0, size - 1) else "empty"
          for x in range(size)] for y in range(size)]
    x = int(rng.integers(2, size - 2))
    for y in range(1, size - 1):
        g[y][x] = "wall"
    g[int(rng.integers(1, size - 1))][x] = "empty"
    g[size - 2][size - 2] = "goal"
    return g


def _walk(rng, grid, steps):
    """A random policy on MiniGrid's rules for left, right and forward (the others
    change nothing here): transitions of the agent-centred rotated view."""
    size = len(grid)
    free = [(x, y) for y in range(size) for x in range(size) if grid[y][x] == "empty"]
    pos = free[int(rng.integers(len(free)))]
    d = int(rng.integers(4))
    out = []
    for _ in range(steps):
        a = ACTIONS[int(rng.integers(len(ACTIONS)))]
        p = percept(grid, pos, d, NOTHING)
        if a == "left":
            d = (d - 1) % 4
        elif a == "right":
            d = (d + 1) % 4
        elif a == "forward":
            nx, ny = pos[0] + DIRECTIONS[d][0], pos[1] + DIRECTIONS[d][1]
            if grid[ny][nx] != "wall":
                pos = (nx, ny)
        out.append((p, a, percept(grid, pos, d, NOTHING)))
        if grid[pos[1]][pos[0]] == "goal":      # an episode ends on the goal
            pos, d = free[int(rng.integers(len(free)))], int(rng.integers(4))
    return out


LABELS = ("empty", "goal", "nothing", "outside", "wall")


def _model(name, size, worlds, steps, seed=0):
    rng = np.random.default_rng(seed)
    side = 2 * size - 1
    m = WorldModel(name, Vocabulary((side, side), ACTIONS, LABELS, ATTRIBUTES, False),
                   search="relative")
    for _ in range(worlds):
        m.add_many(_walk(rng, _rooms(rng, size), steps))
    m.learn()
    return m


def _scores(m, transitions):
    cells = right = exact = 0
    for p, a, n in transitions:
        pred = m.predict(p, a)
        cells += len(n)
        right += sum(x == y for x, y in zip(pred, n))
        exact += tuple(pred) == tuple(n)
    return right / cells, exact / len(transitions)


def _unseen(size, seed=100, worlds=3, steps=150):
    rng = np.random.default_rng(seed)
    return [t for _ in range(worlds) for t in _walk(rng, _rooms(rng, size), steps)]


def test_relative_learns_a_rotated_view_from_one_law_with_rotated_copies():
    m = _model("t_rot", 7, worlds=6, steps=300)             # 13x13 view, 170 cells
    acc, exact = _scores(m, _unseen(7))
    assert acc == 1.0 and exact == 1.0
    # the law of a cell off the agent: a turn copies the cell at its position rotated
    # about the agent (left: offset (DR, DC) shows what was at (-DC, DR))
    side, c = 13, 6
    cell = (c - 2) * side + (c + 1) + 1                     # offset (-2, 1)
    tree = m.trees()[cell]
    branches = dict((v, t) for v, t in tree[3])
    assert tree[:2] == ["split", "action"]
    assert branches["left"] == ["copy", (c - 1) * side + (c - 2) + 1]    # (-1, -2)
    assert branches["right"] == ["copy", (c + 1) * side + (c + 2) + 1]   # (1, 2)


def test_plain_swipl_answers_a_relative_model_as_predict(tmp_path):
    m = _model("t_rot_file", 5, worlds=4, steps=200)
    m.save(tmp_path / "m.pl")
    queries = [(p, a) for p, a, _ in _unseen(5, steps=20)]
    plain = plain_next(tmp_path / "m.pl", queries)
    assert plain == [m.predict(p, a) for p, a in queries]


def test_a_rotated_model_resized_to_a_larger_view_predicts_larger_worlds():
    m = _model("t_rot_resize", 6, worlds=6, steps=300)      # 11x11 views
    m.resize((17, 17))
    acc, exact = _scores(m, _unseen(9))                     # 9x9 worlds: 17x17 views
    assert acc == 1.0 and exact == 1.0


def test_minigrid_11x11_model_predicts_17x17_minigrid_views():
    import sys
    from conftest import ROOT
    sys.path.insert(0, str(ROOT / "benchmarks"))
    from minigrid_vocab import record

    train = (record("MiniGrid-Empty-Random-6x6-v0", range(5), 300)
             + record("MiniGrid-LavaGapS6-v0", range(5), 300))
    test = record("MiniGrid-SimpleCrossingS9N1-v0", range(100, 102), 150)
    labels = sorted({v for t in train + test for v in t.percept + t.next})
    m = WorldModel("t_mg_resize", Vocabulary((11, 11), ACTIONS, tuple(labels), ATTRIBUTES,
                                             False), search="relative")
    m.add_many((t.percept, t.action, t.next) for t in train)
    m.learn()
    m.resize((17, 17))
    assert m.shape == (17, 17)
    acc, exact = _scores(m, [(t.percept, t.action, t.next) for t in test])
    assert acc >= 0.999 and exact >= 0.95


def test_predict_resizes_a_model_with_attributes(tmp_path):
    from click.testing import CliRunner

    from lead1.cli import main
    from lead1.model.transitions import Transition, write_transitions

    rng = np.random.default_rng(0)
    train = [t for _ in range(6) for t in _walk(rng, _rooms(rng, 6), 300)]
    test = [t for _ in range(2) for t in _walk(rng, _rooms(rng, 9), 60)]
    for name, side, ts in (("t11", 11, train), ("t17", 17, test)):
        write_transitions(tmp_path / f"{name}.jsonl",
                          [Transition((side, side), p, a, n, attributes=ATTRIBUTES)
                           for p, a, n in ts])
    runner = CliRunner()
    r = runner.invoke(main, ["learn", str(tmp_path / "t11.jsonl"), "--search", "relative",
                             "--out", str(tmp_path / "m.pl")])
    assert r.exit_code == 0, r.output
    r = runner.invoke(main, ["predict", str(tmp_path / "m.pl"), str(tmp_path / "t17.jsonl"),
                             "--out", str(tmp_path / "p.jsonl")])
    assert r.exit_code == 0, r.output
    assert "relative law stated for 17x17 views" in r.output
    assert "0 cells without a prediction" in r.output


_FORWARD_LAWS = (
    "findall(_L, ( between(1, G, _C), tree:model_tree(Mo, _C, _T),"
    "              _T = split(action, _Bs, none), memberchk(forward-_S, _Bs),"
    "              tree_relative:relative_tree(_S, _C, H-W, false, _L) ), _Ls),"
    "msort(_Ls, _Sorted), clumped(_Sorted, _Counts),"
    "findall(_N, member(_-_N, _Counts), Ns),"
    "tree:model_consistent(Mo, Violations)")


def test_relative_updates_keep_one_shared_forward_law_through_a_run(prolog):
    """The agent's way (update after update, no full build): the sampled cells' laws are
    restated for the others, so the model is a few laws, not one tree per cell, and every
    tree stays consistent with every stored instance (docs/minigrid.md)."""
    rng = np.random.default_rng(3)
    side = 2 * 5 - 1
    m = WorldModel("t_upd", Vocabulary((side, side), ACTIONS, LABELS, ATTRIBUTES, False),
                   search="relative")
    for _ in range(3):
        for t in _walk(rng, _rooms(rng, 5), 120):
            m.update(*t)
    r = prolog.query_once(_FORWARD_LAWS, {"Mo": m.name, "G": side * side, "H": side, "W": side})
    assert r["Violations"] == []
    counts = sorted(r["Ns"], reverse=True)
    # one forward law for most of the 81 cells (in the full-build-free run before the
    # update restated laws, every cell kept its own tree: dozens of forms)
    assert counts[0] >= 0.6 * side * side, counts
    assert len(counts) <= 16, counts
    # and the model predicts unseen worlds as a full build does
    right, _ = _scores(m, _unseen(5))
    assert right > 0.98
    m.clear()



_STEP_READING = (
    "findall(_C-_L, ( between(1, G, _C), tree:model_tree(Mo, _C, _T),"
    "                 _T = split(action, _Bs, none), memberchk(forward-_S, _Bs),"
    "                 tree_relative:relative_tree(_S, _C, H-W, false, _R),"
    "                 _R = split(a(-1, 0), _Vs, _), memberchk(empty-_L0, _Vs),"
    "                 term_string(_L0, _L) ), Pairs)")


def test_relative_updates_give_the_sampled_cells_the_shared_law_where_it_holds(prolog):
    """The cells beside the agent are sampled (searched on a misprediction), and their
    own search reads a step forward as "keeps its label" where the shared law reads "takes
    the label of the cell ahead" (the two differ only when a goal passes beside the
    agent); the update gives them the shared law where it holds, so a plan sees the goal
    come alongside."""
    rng = np.random.default_rng(3)
    side = 2 * 5 - 1
    m = WorldModel("t_upd_sample", Vocabulary((side, side), ACTIONS, LABELS, ATTRIBUTES,
                                              False), search="relative")
    for _ in range(3):
        for t in _walk(rng, _rooms(rng, 5), 120):
            m.update(*t)
    r = prolog.query_once(_STEP_READING, {"Mo": m.name, "G": side * side, "H": side,
                                          "W": side})
    step = dict(r["Pairs"])
    agent = (side // 2) * side + side // 2 + 1
    readings = [step.get(c) for c in range(1, side * side + 1)]
    assert readings.count("leaf(c(-1,0))") >= 0.6 * side * side, step
    assert [step.get(agent - 1), step.get(agent + 1)] == ["leaf(c(-1,0))"] * 2, step
    m.clear()


def test_an_agents_forward_law_keeps_its_wall_test_on_every_cell(tmp_path):
    """MiniGrid's forward law ("takes the label of the cell ahead of it, unless a wall is
    in front of the agent") is read at the sampled cells beside the agent; a step onto the
    goal, rare, leaves those cells as they were either way, so they read that branch as
    "keeps its label". A far cell whose goal steps refute that reading once took a tree
    of its own with no wall test ("takes the label of the cell ahead", which its data
    could not refute), and plans walked through walls. With the law's other readings
    among its candidates, every cell below the top row takes the one law."""
    from click.testing import CliRunner
    from lead1.cli import main
    runner = CliRunner()
    r = runner.invoke(main, ["run", "--env", "MiniGrid-Empty-8x8-v0", "--epochs", "8",
                             "--seed", "7303", "--out", str(tmp_path / "r.jsonl"),
                             "--model-out", str(tmp_path / "m.pl")])
    assert r.exit_code == 0, r.output
    r = runner.invoke(main, ["rules", "show", str(tmp_path / "m.pl")])
    assert r.exit_code == 0, r.output
    forward = r.output.split("\nforward:")[1].split("\n\n")[0]
    unconditional = re.compile(r"^  cells? [0-9, -]+( \(\d+ cells\))?: takes the label of "
                               r"the cell ahead of it$", re.M)
    assert not unconditional.search(forward), forward
    groups = re.split(r"\n(?=  cells? \d)", forward)[1:]
    walled = sum(int(m.group(1)) if (m := re.search(r"\((\d+) cells\)", g)) else 1
                 for g in groups if "(cell 98) is wall: keeps its label" in g
                 or "/wall: keeps its label" in g)
    assert walled == 225, forward


def test_a_law_without_the_wall_test_is_not_stated_where_the_law_with_it_holds(tmp_path):
    """FourRooms (37 x 37 view): "takes the label of the cell ahead", with no wall test, is
    refuted only at cells where a blocked step changed something, so after six episodes it
    held for 1,176 of the 1,369 cells, more than the law with the wall test (whose goal
    branch the sampled cells read from one goal step), and was stated for them: planned
    walks went through walls, and seed 7302 sat in capped searches at 10 s a step. With
    the widened laws ranked beside their own, the law with the wall test holds for every
    cell and is stated for all of them."""
    from click.testing import CliRunner
    from lead1.cli import main
    runner = CliRunner()
    r = runner.invoke(main, ["run", "--env", "MiniGrid-FourRooms-v0", "--epochs", "6",
                             "--seed", "7302", "--out", str(tmp_path / "r.jsonl"),
                             "--model-out", str(tmp_path / "m.pl")])
    assert r.exit_code == 0, r.output
    r = runner.invoke(main, ["rules", "show", str(tmp_path / "m.pl"), "--action", "forward"])
    assert r.exit_code == 0, r.output
    groups = re.split(r"\n(?=  cells? \d)", r.output.split("\nforward:")[1])[1:]
    size = {g: int(m.group(1)) if (m := re.search(r"\((\d+) cells\)", g.split("\n")[0])) else 1
            for g in groups}
    walled = sum(n for g, n in size.items() if "is wall: keeps its label" in g
                 or "/wall: keeps its label" in g)
    top_row = sum(n for g, n in size.items() if g.startswith("  cells 1-37 (37 cells): becomes outside"))
    assert walled + top_row == 37 * 37, r.output
