"""Task files: the ten shipped tasks, the loader's validation, and `lead1 tasks` / `show`."""
from __future__ import annotations

import re
from pathlib import Path

import pytest
from click.testing import CliRunner

from lead1.cli import main
from lead1.errors import InputError
from lead1.envs.tasks import load_task, parse_task, task_paths
from lead1.envs.world import OBSTACLES

# The paper's Table 1 (docs/reconstruction.md#tasks-and-verdicts), sizes and epochs reconstructed:
# (environment, initial state, goal mode, given by, size, epochs)
TABLE1 = {
    1: ("fixed", "fixed", "fixed", "injection", 3, 200),
    2: ("fixed", "fixed", "fixed", "injection", 5, 200),
    3: ("fixed", "fixed", "fixed", "injection", 7, 200),
    4: ("fixed", "random", "fixed", "injection", 5, 500),
    5: ("fixed", "random", "random", "injection", 5, 500),
    6: ("fixed", "random", "predicate", "reinforcement", 5, 500),
    7: ("fixed", "random", "predicate", "reinforcement", 7, 500),
    8: ("variable", "random", "random", "injection", 5, 500),
    9: ("variable", "random", "predicate", "reinforcement", 5, 500),
    10: ("variable", "random", "predicate", "reinforcement", 7, 500),
}


def test_ten_task_files():
    assert [p.name for p in task_paths()] == [f"task{n:02d}.toml" for n in range(1, 11)]


@pytest.mark.parametrize("n", range(1, 11))
def test_task_matches_spec_table(n):
    t = load_task(n)
    env, start, goal, given, size, epochs = TABLE1[n]
    assert t.name == f"task{n:02d}" and t.number == n
    assert (t.world.kind, t.start.mode, t.goal.mode, t.goal.given_by) == (env, start, goal,
                                                                           given)
    assert t.world.size == (size, size) and t.epochs == epochs and t.step_cap == 200
    assert (t.world.topology, t.world.view) == ("torus", "egocentric")
    if goal == "predicate":
        assert (t.goal.predicate, t.goal.label) == ("next_to", "tree")
    if env == "variable":
        assert t.world.obstacle_fraction == 0.3 and t.world.layout is None


def test_load_by_number_name_and_path():
    by_number = load_task(4)
    assert load_task("4") == by_number
    assert load_task("task04") == by_number
    assert load_task("task4") == by_number
    assert load_task(str(by_number.path)) == by_number
    assert load_task(Path(by_number.path)) == by_number
    for bad in (0, 11, "task11", "nonsense"):
        with pytest.raises(InputError, match="no task"):
            load_task(bad)


@pytest.mark.parametrize("n", [n for n in TABLE1 if TABLE1[n][0] == "fixed"])
def test_fixed_layouts_are_varied_and_unambiguous(n):
    t = load_task(n)
    w = t.fixed_world()
    assert w.ambiguous_cells() == []
    cells = [x for row in w.layout for x in row]
    if n == 1:
        assert "tree" in cells
    else:
        assert cells.count("tree") >= 2 and "rock" in cells and "water" in cells
    # every passable cell reaches every other (random starts and goals stay solvable)
    comps = {w.component(p) for p in w.passable_cells()}
    assert len(comps) == 1


def test_fixed_start_goal_paths_are_non_trivial():
    lengths = {}
    for n in (1, 2, 3):
        t = load_task(n)
        w = t.fixed_world()
        lengths[n] = w.shortest_path_length(t.start.position, {t.goal.position})
        (r0, c0), (r1, c1), (h, wd) = t.start.position, t.goal.position, t.world.size
        manhattan = (min(abs(r0 - r1), h - abs(r0 - r1))
                     + min(abs(c0 - c1), wd - abs(c0 - c1)))
        if n > 1:
            assert lengths[n] > manhattan  # obstacles force a detour
    assert lengths == {1: 2, 2: 6, 3: 7}


def test_predicate_tasks_have_non_goal_starts():
    for n in (6, 7):
        w = load_task(n).fixed_world()
        goals = set(w.goal_states("tree"))
        assert 0 < len(goals) < len(w.passable_cells()) / 2


# -- validation -------------------------------------------------------------------------
BASE = '''name = "bad"
epochs = 10
step_cap = 50

[world]
kind = "fixed"
size = [3, 4]
layout = """
. s . T
R . W .
. f . ."""

[start]
mode = "fixed"
position = [0, 0]

[goal]
mode = "fixed"
position = [2, 3]
given_by = "injection"
'''

VARIABLE = '''name = "var"
epochs = 10
[world]
kind = "variable"
size = [5, 5]
[start]
mode = "random"
[goal]
mode = "predicate"
predicate = "next_to"
label = "tree"
given_by = "reinforcement"
'''


def edit(text, old, new):
    assert old in text, old
    return text.replace(old, new, 1)


RANDOM_START = edit(BASE, 'mode = "fixed"\nposition = [0, 0]', 'mode = "random"')
LAYOUT = ". s . T\nR . W .\n. f . ."
PREDICATE_3X3 = edit(VARIABLE, 'kind = "variable"\nsize = [5, 5]',
                     'kind = "fixed"\nsize = [3, 3]\nlayout = """\n. s .\nf . .\n. . T"""')


def test_bases_are_valid():
    for text in (BASE, VARIABLE, RANDOM_START, PREDICATE_3X3):
        assert parse_task(text, "base.toml")


# (case, the bad text (one edit of a valid file), field, fragment of the message)
BAD = [
    ("unknown label character", edit(BASE, ". f . .", ". x . ."), "world.layout",
     "row 3: unknown label character 'x'"),
    ("agent is not a label", edit(BASE, ". f . .", ". A . ."), "world.layout",
     "unknown label character 'A'"),
    ("unseparated characters", edit(BASE, ". f . .", ". f.."), "world.layout",
     "not one character"),
    ("ragged rows", edit(BASE, "R . W .", "R . W"), "world.layout",
     "ragged rows: row 2 has 3 cells, row 1 has 4"),
    ("size mismatch rows", edit(BASE, "size = [3, 4]", "size = [4, 4]"), "world.layout",
     "size mismatch: the layout is 3x4, world.size says 4x4"),
    ("size mismatch columns", edit(BASE, "size = [3, 4]", "size = [3, 5]"), "world.layout",
     "size mismatch"),
    ("goal on an obstacle", edit(BASE, "position = [2, 3]", "position = [1, 2]"),
     "goal.position", "[1, 2] is on an obstacle (water)"),
    ("start on an obstacle", edit(BASE, "position = [0, 0]", "position = [0, 3]"),
     "start.position", "on an obstacle (tree)"),
    ("goal outside the world", edit(BASE, "position = [2, 3]", "position = [3, 0]"),
     "goal.position", "outside the 3x4 world"),
    # the goal (2, 3) walled in, the wrap included: (1, 3), (0, 3), (2, 2), (2, 0)
    ("unreachable goal from the start", edit(BASE, LAYOUT, ". s . R\nR . W R\nW f R ."),
     "goal.position", "unreachable goal: [2, 3] cannot be reached from the start [0, 0]"),
    # (0, 0) walled in: (0, 1), (1, 0), (2, 0), (0, 3)
    ("unreachable goal from a random start",
     edit(RANDOM_START, LAYOUT, ". R . T\nR . W .\nW f . ."), "goal.position",
     "unreachable goal: [2, 3] cannot be reached from passable cell [0, 0]"),
    ("random goals in a disconnected world",
     edit(edit(RANDOM_START, LAYOUT, ". R . T\nR . W .\nW f . ."),
          'mode = "fixed"\nposition = [2, 3]', 'mode = "random"'),
     "goal.mode", "unreachable goal: passable cells [0, 0] and [0, 2] are not connected"),
    ("start is the goal", edit(BASE, "position = [2, 3]", "position = [0, 0]"),
     "goal.position", "is the start"),
    ("unknown start mode", edit(BASE, 'mode = "fixed"', 'mode = "sometimes"'),
     "start.mode", "unknown value 'sometimes' (expected one of: fixed, random)"),
    ("unknown goal mode", edit(BASE, 'mode = "fixed"\nposition = [2, 3]', 'mode = "near"'),
     "goal.mode", "unknown value 'near'"),
    ("unknown world kind", edit(BASE, 'kind = "fixed"', 'kind = "wobbly"'), "world.kind",
     "unknown value 'wobbly'"),
    ("unknown topology", edit(BASE, 'kind = "fixed"', 'kind = "fixed"\ntopology = "klein"'),
     "world.topology", "unknown value 'klein'"),
    ("unknown view", edit(BASE, 'kind = "fixed"', 'kind = "fixed"\nview = "birdseye"'),
     "world.view", "unknown value 'birdseye'"),
    ("unknown given_by", edit(BASE, 'given_by = "injection"', 'given_by = "telepathy"'),
     "goal.given_by", "unknown value 'telepathy'"),
    ("missing epochs", edit(BASE, "epochs = 10\n", ""), "epochs", "missing"),
    ("missing name", edit(BASE, 'name = "bad"\n', ""), "name", "missing"),
    ("missing layout", edit(BASE, f'layout = """\n{LAYOUT}"""\n', ""), "world.layout",
     "missing (a fixed world needs a layout)"),
    ("missing start position", edit(BASE, "position = [0, 0]\n", ""), "start.position",
     "missing (start mode 'fixed' needs a position)"),
    ("missing goal table", edit(BASE, BASE[BASE.index("[goal]"):], ""), "goal", "missing"),
    ("missing given_by", edit(BASE, 'given_by = "injection"\n', ""), "goal.given_by",
     "missing"),
    ("missing predicate label", edit(VARIABLE, 'label = "tree"\n', ""), "goal.label",
     "missing"),
    ("epochs a string", edit(BASE, "epochs = 10", 'epochs = "10"'), "epochs",
     "must be an integer, not a string '10'"),
    ("epochs a boolean", edit(BASE, "epochs = 10", "epochs = true"), "epochs",
     "must be an integer, not a boolean"),
    ("epochs a float", edit(BASE, "epochs = 10", "epochs = 10.5"), "epochs",
     "must be an integer, not a number"),
    ("epochs zero", edit(BASE, "epochs = 10", "epochs = 0"), "epochs", "at least 1"),
    ("step_cap negative", edit(BASE, "step_cap = 50", "step_cap = -3"), "step_cap",
     "at least 1"),
    ("size not a pair", edit(BASE, "size = [3, 4]", "size = [3]"), "world.size",
     "must be [rows, columns]"),
    ("size of strings", edit(BASE, "size = [3, 4]", 'size = ["3", "4"]'), "world.size",
     "must be [rows, columns]"),
    ("position a string", edit(BASE, "position = [2, 3]", 'position = "2, 3"'),
     "goal.position", "must be [row, col]"),
    ("layout not a string", edit(BASE, f'layout = """\n{LAYOUT}"""', "layout = 3"),
     "world.layout", "must be a string, not an integer"),
    ("world not a table",
     edit(BASE, BASE[BASE.index("[world]"):BASE.index("[start]")], 'world = "big"\n\n'),
     "world", "must be a table"),
    ("unknown top-level field", edit(BASE, "epochs = 10", "epochs = 10\nepoch = 3"),
     "epoch", "unknown field"),
    ("unknown goal field",
     edit(BASE, 'given_by = "injection"', 'given_by = "injection"\nreward = 2'),
     "goal.reward", "unknown field"),
    ("predicate goal given by injection",
     edit(VARIABLE, 'given_by = "reinforcement"', 'given_by = "injection"'),
     "goal.given_by", "use 'reinforcement'"),
    ("unknown predicate", edit(VARIABLE, 'predicate = "next_to"', 'predicate = "far_from"'),
     "goal.predicate", "unknown value 'far_from'"),
    ("unknown predicate label", edit(VARIABLE, 'label = "tree"', 'label = "cactus"'),
     "goal.label", "unknown label 'cactus'"),
    ("fixed start in a variable world",
     edit(VARIABLE, 'mode = "random"', 'mode = "fixed"\nposition = [0, 0]'),
     "start.mode", "variable world needs start mode 'random'"),
    ("layout in a variable world",
     edit(VARIABLE, "size = [5, 5]", 'size = [5, 5]\nlayout = ". ."'), "world.layout",
     "not allowed here"),
    ("obstacle fraction out of range",
     edit(VARIABLE, "size = [5, 5]", "size = [5, 5]\nobstacle_fraction = 1.5"),
     "world.obstacle_fraction", "in [0, 1)"),
    ("obstacle fraction in a fixed world",
     edit(BASE, 'kind = "fixed"', 'kind = "fixed"\nobstacle_fraction = 0.3'),
     "world.obstacle_fraction", "not allowed here"),
    ("position with a random goal",
     edit(BASE, 'mode = "fixed"\nposition = [2, 3]', 'mode = "random"\nposition = [2, 3]'),
     "goal.position", "only with goal mode 'fixed'"),
    ("symmetric view", edit(BASE, LAYOUT, ". T . T\n. . . .\n. s . s"), "world.layout",
     "cells [0, 0] and [0, 2] show the same percept"),
    ("predicate without a tree", edit(PREDICATE_3X3, ". . T", ". . R"), "goal.label",
     "no passable cell is next to a tree"),
    ("fixed start already next to a tree",
     edit(PREDICATE_3X3, 'mode = "random"', 'mode = "fixed"\nposition = [1, 2]'),
     "start.position", "[1, 2] is already next to a tree"),
]


@pytest.mark.parametrize("text, field, fragment", [b[1:] for b in BAD],
                         ids=[b[0] for b in BAD])
def test_bad_task_file(tmp_path, text, field, fragment):
    path = tmp_path / "task.toml"
    path.write_text(text)
    with pytest.raises(InputError) as e:
        load_task(str(path))
    msg = str(e.value)
    assert msg.startswith(f"{path}: field '{field}': "), msg
    assert fragment in msg, msg
    assert "\n" not in msg


def test_bad_toml_syntax_names_the_line(tmp_path):
    path = tmp_path / "task.toml"
    lines = BASE.splitlines()
    lines.insert(3, "step cap = 9")  # line 4: a key with a blank in it
    path.write_text("\n".join(lines))
    with pytest.raises(InputError) as e:
        load_task(path)
    msg = str(e.value)
    assert re.match(rf"{re.escape(str(path))}:4: bad TOML: ", msg), msg
    assert "\n" not in msg


def test_missing_and_unreadable_files(tmp_path):
    with pytest.raises(InputError, match="no such task file"):
        load_task(tmp_path / "nope.toml")
    bad = tmp_path / "latin1.toml"
    bad.write_bytes(b"name = \"caf\xe9\"\n")
    with pytest.raises(InputError, match=r"latin1.toml:1: not UTF-8 text \(byte 0xe9\)"):
        load_task(bad)


# -- CLI --------------------------------------------------------------------------------
def test_cli_tasks_lists_table1():
    result = CliRunner().invoke(main, ["tasks"])
    assert result.exit_code == 0, result.output
    rows = [ln.split() for ln in result.output.splitlines()
            if re.match(r"\s*\d+\s+task\d\d", ln)]
    assert [r[0] for r in rows] == [str(n) for n in range(1, 11)]
    for r in rows:
        n = int(r[0])
        env, start, goal, given, size, epochs = TABLE1[n]
        assert r[1] == f"task{n:02d}" and r[2] == env and r[3] == start
        assert r[-3:] == [given, f"{size}x{size}", str(epochs)]
        assert ("next to a tree" in " ".join(r)) == (goal == "predicate")


@pytest.mark.parametrize("n", range(1, 11))
def test_cli_show_every_task(n):
    result = CliRunner().invoke(main, ["show", str(n), "--seed", "7"])
    assert result.exit_code == 0, result.output
    out = result.output
    assert out.startswith(f"task{n:02d}:")
    assert "view at S (egocentric)" in out
    size = TABLE1[n][4]
    cell = "[.sfTRWSGg]"
    grid = [ln for ln in out.splitlines()
            if re.fullmatch(f"{cell}( {cell}){{{size - 1}}}", ln[:2 * size - 1])]
    assert len(grid) == size
    world_rows = [ln.split()[:size] for ln in grid]
    assert sum(row.count("S") for row in world_rows) == 1
    single_goal = TABLE1[n][2] != "predicate"
    assert sum(row.count("G") for row in world_rows) == (1 if single_goal else 0)
    assert ("view at G" in out) == single_goal
    if not single_goal:
        assert any("g" in row for row in world_rows)


def test_cli_show_draws_task1_and_its_views():
    result = CliRunner().invoke(main, ["show", "task01"])
    assert result.exit_code == 0
    lines = result.output.splitlines()
    i = next(k for k, ln in enumerate(lines) if ln.startswith("world"))
    # world with S and G | the view at S (the world itself) | the view at G
    assert [ln.split() for ln in lines[i + 1:i + 4]] == [
        [".", "s", "G", ".", "s", ".", "f", ".", "T"],
        ["s", "S", ".", "s", ".", ".", "s", ".", "."],
        ["T", "f", ".", "T", "f", ".", ".", ".", "s"],
    ]
    assert "optimal path length 2" in result.output


def test_cli_show_seed_changes_variable_epoch():
    a = CliRunner().invoke(main, ["show", "8", "--seed", "1"]).output
    b = CliRunner().invoke(main, ["show", "8", "--seed", "1"]).output
    c = CliRunner().invoke(main, ["show", "8", "--seed", "2"]).output
    assert a == b and a != c


def test_cli_bad_task_file_is_one_line_and_exit_1(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(edit(BASE, ". f . .", ". x . ."))
    result = CliRunner().invoke(main, ["show", str(path)])
    assert result.exit_code == 1
    assert result.stdout == ""
    assert result.stderr.splitlines() == [
        f"lead1: error: {path}: field 'world.layout': row 3: unknown label character "
        f"'x' (expected one of: . s f T R W #)"]


def test_cli_unknown_task():
    result = CliRunner().invoke(main, ["show", "42"])
    assert result.exit_code == 1
    assert result.stderr.strip() == "lead1: error: no task 42: tasks are numbered 1-10"


def test_obstacles_block_in_every_fixed_task():
    """A sanity link between task files and worlds: obstacles are where the file says."""
    for n in range(1, 8):
        w = load_task(n).fixed_world()
        for r, row in enumerate(w.layout):
            for c, lab in enumerate(row):
                assert w.passable((r, c)) == (lab not in OBSTACLES)
