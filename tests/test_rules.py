"""Model files (prolog/rules.pl) and their readable forms (lead1 rules show / diff).

Trees here are hand-built, so these tests need nothing of the learner: the golden file
is written from tests/data/golden_trees.pl by rules.pl alone in a plain swipl process.
"""
from __future__ import annotations

import random
import subprocess
from pathlib import Path

import pytest
from click.testing import CliRunner

from conftest import ROOT, plain_next, swipl_exe
from lead1.cli import main

DATA = Path(__file__).resolve().parent / "data"
LABELS = ["ground", "sand", "flower", "tree", "rock", "water"]
OBSTACLES = ["rock", "tree", "water"]
ACTIONS = ["up", "down", "left", "right"]
MOVE = {"up": (-1, 0), "down": (1, 0), "left": (0, -1), "right": (0, 1)}


def write_golden(out: Path) -> None:
    goal = (f"consult({str(DATA / 'golden_trees.pl')!r}), "
            f"use_module({str(ROOT / 'prolog' / 'rules')!r}), "
            "findall(C-T, golden_tree(C, T), Ts), tree:set_model_trees(golden, Ts), "
            f"set_model_shape(golden, 3, 3), save_model(golden, {str(out)!r})")
    proc = subprocess.run([swipl_exe(), "-q", "-g", goal, "-t", "halt"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr


def eval_tree(tree, percept, action):
    """An independent reading of a tree in the nested-list form (1-based cells)."""
    if tree is None:
        return None
    kind = tree[0]
    if kind == "class":
        return tree[1]
    if kind == "copy":
        return percept[tree[1] - 1]
    _, attr, j, branches, other = tree
    value = action if attr == "action" else percept[j - 1]
    for v, sub in branches:
        if v == value:
            return eval_tree(sub, percept, action)
    return None if other == "none" else eval_tree(other, percept, action)


GOLDEN_TREES = {
    1: ["split", "action", 0,
        [["left", ["copy", 2]],
         ["right", ["split", "cell", 5, [["rock", ["copy", 1]], ["tree", ["copy", 1]]],
                    ["copy", 3]]]],
        ["class", "ground"]],
    2: ["class", "sand"],
    3: ["split", "cell", 4,
        [["rock", ["split", "action", 0, [["up", ["class", "rock"]]], ["copy", 7]]]], "none"],
    4: ["split", "action", 0, [["down", ["class", "rock"]]], ["class", "water"]],
    9: ["split", "cell", 6, [["water", ["copy", 9]]],
        ["split", "cell", 8, [["flower", ["class", "flower"]], ["sand", ["class", "sand"]]],
         "none"]],
}


def torus_law(h: int, w: int) -> dict:
    """The true law of an egocentric torus view (the agent at the centre): a move into an
    obstacle changes nothing, any other move shifts every cell by one."""
    ar, ac = h // 2, w // 2

    def cell(r, c):
        return (r % h) * w + (c % w) + 1
    trees = {}
    for c in range(1, h * w + 1):
        r, k = (c - 1) // w, (c - 1) % w
        branches = []
        for a in sorted(ACTIONS):
            dr, dc = MOVE[a]
            front = cell(ar + dr, ac + dc)
            branches.append([a, ["split", "cell", front, [[o, ["copy", c]] for o in OBSTACLES],
                                 ["copy", cell(r + dr, k + dc)]]])
        trees[c] = ["split", "action", 0, branches, "none"]
    return trees


def torus_step(percept, action, h, w):
    dr, dc = MOVE[action]
    front = ((h // 2 + dr) % h) * w + (w // 2 + dc) % w
    if percept[front] in OBSTACLES:
        return list(percept)
    return [percept[((r + dr) % h) * w + (k + dc) % w] for r in range(h) for k in range(w)]


def save_trees(prolog, trees, shape, path, name="handbuilt"):
    from lead1.model.world_model import WorldModel

    m = WorldModel(name, shape)
    m.set_trees(trees)
    m.save(path)
    return m


# --- the emitted file ------------------------------------------------------------------

def test_golden_model_file_text(tmp_path):
    out = tmp_path / "golden.pl"
    write_golden(out)
    assert out.read_text(encoding="utf-8") == (DATA / "golden_model.pl").read_text(encoding="utf-8")


def test_golden_file_in_plain_swipl_agrees_with_its_trees(tmp_path):
    rng = random.Random(7)
    queries = []
    for _ in range(300):
        p = [rng.choice(LABELS) for _ in range(9)]
        queries.append((p, rng.choice(ACTIONS)))
    got = plain_next(DATA / "golden_model.pl", queries)
    assert len(got) == len(queries)
    unknown = 0
    for (p, a), row in zip(queries, got):
        want = [eval_tree(GOLDEN_TREES.get(c), p, a) for c in range(1, 10)]
        assert row == want, (p, a)
        unknown += row.count(None)
    assert unknown > 0  # the sample reaches "no prediction" cases too


def test_load_gives_the_trees_and_save_gives_the_text_back(prolog, tmp_path):
    from lead1.model.world_model import WorldModel

    m = WorldModel("golden", (1, 1))
    m.load(DATA / "golden_model.pl")
    assert m.shape == (3, 3)
    assert m.trees() == GOLDEN_TREES
    out = tmp_path / "again.pl"
    m.save(out)
    assert out.read_text() == (DATA / "golden_model.pl").read_text()


def test_a_model_file_written_before_the_split_loads_to_the_same_trees(prolog, tmp_path):
    """golden_model_before.pl is the golden file as the formatted-text writer wrote it
    (``A = up``); portray_clause writes ``A=up``: the same term, the same trees."""
    from lead1.model.world_model import WorldModel

    before = (DATA / "golden_model_before.pl").read_text()
    assert "    A = up.\n" in before
    m = WorldModel("golden", (1, 1))
    m.load(DATA / "golden_model_before.pl")
    assert m.trees() == GOLDEN_TREES
    out = tmp_path / "again.pl"
    m.save(out)
    assert out.read_text() == before.replace("    A = up.\n", "    A=up.\n")


def test_reload_replaces_the_old_trees(prolog, tmp_path):
    from lead1.model.world_model import WorldModel

    one = tmp_path / "one.pl"
    save_trees(prolog, {5: ["class", "rock"]}, (3, 3), one, "one_tree")
    m = WorldModel("reloaded", (3, 3))
    m.load(DATA / "golden_model.pl")
    m.load(one)
    assert m.trees() == {5: ["class", "rock"]}
    m.load(DATA / "golden_model.pl")
    assert m.trees() == GOLDEN_TREES


def test_written_whole_or_not_at_all(prolog, tmp_path):
    from lead1.errors import OutputError
    from lead1.model.world_model import WorldModel

    m = WorldModel("whole", (3, 3))
    m.set_trees(GOLDEN_TREES)
    with pytest.raises(OutputError, match=r"no-such-dir/m\.pl: cannot write model file"):
        m.save(tmp_path / "no-such-dir" / "m.pl")
    target = tmp_path / "m.pl"
    target.write_text("old")
    m.save(target)
    assert target.read_text().startswith("%  LEAD1 world model whole")
    assert [p.name for p in tmp_path.iterdir()] == ["m.pl"]  # no temporary file left


def test_goal_test_travels_in_the_model_file(prolog, tmp_path):
    from lead1.model.world_model import WorldModel

    m = WorldModel("with_goal", (3, 3))
    m.set_trees({1: ["class", "sand"]})
    prolog.query_once("rules:set_goal_clauses(M, [(goal(_P) :- near(_P, tree, 1))])",
                      {"M": "with_goal"})
    f = tmp_path / "goal.pl"
    m.save(f)
    text = f.read_text()
    assert "goal(A) :-\n    near(A, tree, 1)." in text
    back = WorldModel("goal_back", (3, 3))
    back.load(f)
    assert prolog.query_once("goal:goal_rule(M, T)", {"M": "goal_back"})["T"] == \
        "goal(P) :- near(P, tree, 1)."
    # in plain swipl, goal/1 answers with the shape of the same file
    prog = (f":- initialization(main, main).\nmain :- consult({str(f)!r}),\n"
            "  ( goal([ground, ground, ground, ground, ground, tree, ground, ground, ground]) -> writeln(yes) ; writeln(no) ),\n"
            "  ( goal([ground, ground, ground, ground, ground, ground, ground, ground, ground]) -> writeln(yes) ; writeln(no) ).\n")
    script = tmp_path / "q.pl"
    script.write_text(prog)
    proc = subprocess.run([swipl_exe(), str(script)], capture_output=True, text=True, timeout=60)
    assert proc.stdout.split() == ["yes", "no"], proc.stderr


# --- damaged files through the CLI -----------------------------------------------------

@pytest.mark.parametrize("text,line,what", [
    ("shape(3, 3).\nnext(1, _, _, sand).\nnext(2, _, _, rock\n", 3, "syntax error"),
    ("shape(3, 3).\nnext(1, _, _, sand).\nnxt(2, _, _, rock).\n", 3, "unknown clause"),
    ("shape(3, 3).\nnext(1, right, _, sand).\nnext(1, _, P, rock) :- nth1(2, P, rock).\n", 3,
     "inconsistent paths"),
    ("shape(3, 3).\n\nnext(12, _, _, sand).\n", 3, "not a cell"),
    ("shape(3, 3).\nnext(1, jump, _, sand).\n", 2, "unknown action"),
])
def test_damaged_model_file_names_file_and_line(prolog, tmp_path, text, line, what):
    bad = tmp_path / "bad.pl"
    bad.write_text(text)
    for args in (["rules", "show", str(bad)], ["predict", str(bad), str(tmp_path / "t.jsonl")]):
        result = CliRunner().invoke(main, args)
        assert result.exit_code == 1
        assert f"{bad}:{line}:" in result.output and what in result.output, result.output
        assert "Traceback" not in result.output


def test_missing_model_file(prolog, tmp_path):
    result = CliRunner().invoke(main, ["rules", "show", str(tmp_path / "none.pl")])
    assert result.exit_code == 1
    assert "no such model file" in result.output


# --- rules show ------------------------------------------------------------------------

def test_rules_show_says_the_shared_torus_law_once(prolog, tmp_path):
    f = tmp_path / "torus.pl"
    save_trees(prolog, torus_law(5, 5), (5, 5), f)
    result = CliRunner().invoke(main, ["rules", "show", str(f), "--action", "right"])
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert ("  every cell: unless the cell right of the agent (cell 14) is rock/tree/water, "
            "takes the label of its right neighbour; if it is, keeps its label") in lines
    assert "right: 25 cells may change, 0 keep their label, 0 without a prediction" in lines
    assert not any(line.startswith(("up:", "down:", "left:")) for line in lines)
    every = CliRunner().invoke(main, ["rules", "show", str(f)])
    assert every.output.count("every cell: unless") == 4
    assert "the cell above the agent (cell 8)" in every.output


def test_rules_show_lists_a_deviating_cell_on_its_own(prolog, tmp_path):
    trees = torus_law(3, 3)
    trees[7] = ["split", "action", 0, [["right", ["class", "rock"]]], "none"]
    del trees[2]
    f = tmp_path / "odd.pl"
    save_trees(prolog, trees, (3, 3), f)
    result = CliRunner().invoke(main, ["rules", "show", str(f), "--action", "right"])
    assert result.exit_code == 0, result.output
    out = result.output
    assert ("cells 1, 3-6, 8-9 (7 cells): unless the cell right of the agent (cell 6) is "
            "rock/tree/water, takes the label of its right neighbour; if it is, keeps its label") in out
    assert "  cell 7: becomes rock" in out
    assert "  no prediction: cell 2" in out
    left = CliRunner().invoke(main, ["rules", "show", str(f), "--action", "left"]).output
    assert "no prediction: cells 2, 7 (2 cells)" in left


def test_rules_show_groups_laws_relative_to_the_cell(prolog):
    """Tests on a cell's own neighbour (not the agent's) are grouped as well."""
    from lead1.model.laws import describe_rules
    from lead1.model.world_model import WorldModel

    # allocentric-like: after "right" a cell becomes agent if its left neighbour is agent
    trees = {}
    for c in range(1, 10):
        r, k = (c - 1) // 3, (c - 1) % 3
        left = r * 3 + (k - 1) % 3 + 1
        trees[c] = ["split", "cell", left, [["agent", ["class", "agent"]]], ["copy", c]]
    model = WorldModel("cell_relative", (3, 3))
    model.set_trees(trees)
    text = describe_rules(model, ["right"])
    assert ("every cell: if its left neighbour is agent, takes the label of its left "
            "neighbour; otherwise keeps its label") in text


# --- rules diff ------------------------------------------------------------------------

def test_rules_diff(prolog, tmp_path):
    a, b = tmp_path / "a.pl", tmp_path / "b.pl"
    law = torus_law(3, 3)
    save_trees(prolog, law, (3, 3), a, "diff_a")
    other = dict(law)
    other[1] = ["split", "action", 0, [["up", law[1][3][3][1]]], ["class", "rock"]]  # up kept
    del other[9]
    # the same function, written differently: under "cell 6 is rock", "keeps its label"
    # (copy cell 6) is "becomes rock"
    right6 = dict(law[6][3])["right"]
    assert right6[2] == 6
    other[6] = ["split", "action", 0,
                [[x, s] for x, s in law[6][3] if x != "right"]
                + [["right", ["split", "cell", 6, [[o, ["class", o]] for o in OBSTACLES],
                              right6[4]]]],
                "none"]
    save_trees(prolog, other, (3, 3), b, "diff_b")
    result = CliRunner().invoke(main, ["rules", "diff", str(a), str(b)])
    assert result.exit_code == 0, result.output
    lines = result.output.splitlines()
    assert lines[0] == (f"{a} vs {b}: 36 cell-action rules: 29 identical, 3 different, "
                        f"4 only in {a}, 0 only in {b}")
    assert any(line.startswith("  cell 1, down: when") and "becomes rock" in line for line in lines)
    assert f"only in {a}:" in lines
    assert "  right: cell 9" in lines


def _restricted(tree, action):
    """``tree``, cell 1's, restricted to ``action`` as the learner reads it."""
    from lead1.model.laws import action_laws
    from lead1.model.world_model import WorldModel

    model = WorldModel("restricted", (3, 3))
    model.set_trees({1: tree})
    return action_laws(model, action)[1].absolute


def test_diff_is_semantic(prolog):
    from lead1.model.laws import first_difference
    from lead1.model.vocabulary import PAPER_LABELS as VOCABULARY

    restrict = _restricted
    copy_form = ["split", "cell", 4, [["rock", ["copy", 4]]], ["copy", 1]]
    class_form = ["split", "cell", 4, [["rock", ["class", "rock"]]], ["copy", 1]]
    assert first_difference(restrict(copy_form, "up"), restrict(class_form, "up"), VOCABULARY) is None
    differs = ["split", "cell", 4, [["rock", ["class", "tree"]]], ["copy", 1]]
    cons, la, lb = first_difference(restrict(copy_form, "up"), restrict(differs, "up"), VOCABULARY)
    assert cons == {4: frozenset({"rock"})}
    # a split whose branches all agree is no condition at all
    same = ["split", "cell", 2, [["sand", ["copy", 1]]], ["copy", 1]]
    assert first_difference(restrict(same, "up"), ("copy", 1), VOCABULARY) is None


def test_rules_diff_refuses_different_shapes(prolog, tmp_path):
    a, b = tmp_path / "a.pl", tmp_path / "b.pl"
    save_trees(prolog, {1: ["class", "rock"]}, (3, 3), a, "s3")
    save_trees(prolog, {1: ["class", "rock"]}, (5, 5), b, "s5")
    result = CliRunner().invoke(main, ["rules", "diff", str(a), str(b)])
    assert result.exit_code == 1
    assert "do not correspond" in result.output


def test_a_model_file_without_vocabulary_facts_is_the_paper_vocabulary(prolog, tmp_path):
    """Files written before the vocabulary facts existed load as the paper's vocabulary."""
    from lead1.model.world_model import WorldModel
    from lead1.model.vocabulary import paper_vocabulary

    golden = (DATA / "golden_model.pl").read_text()
    old = "".join(line for line in golden.splitlines(keepends=True)
                  if not line.startswith(("actions(", "labels(", "attributes(", "wraps(")))
    assert old != golden
    f = tmp_path / "old.pl"
    f.write_text(old)
    m = WorldModel("old_file", (1, 1))
    m.load(f)
    assert m.vocabulary == paper_vocabulary((3, 3))
    out = tmp_path / "again.pl"
    m.save(out)
    assert out.read_text().replace("old_file", "golden") == golden
