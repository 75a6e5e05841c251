"""Transitions files (lead1/model/transitions.py) and the commands lead1 learn / lead1 predict."""
from __future__ import annotations

import json
import random

import pytest
from click.testing import CliRunner

from lead1.cli import main
from lead1.errors import InputError
from lead1.model.transitions import Transition, read_transitions, write_transitions
from conftest import plain_next
from test_rules import LABELS, torus_step

P9 = ["ground"] * 9
GOOD = {"shape": [3, 3], "percept": P9, "action": "right", "next": P9}


def line(**changes) -> str:
    obj = dict(GOOD)
    for k, v in changes.items():
        if v is None:
            obj.pop(k)
        else:
            obj[k] = v
    return json.dumps(obj)


def write(tmp_path, *lines) -> str:
    f = tmp_path / "t.jsonl"
    f.write_text("".join(x + "\n" for x in lines), encoding="utf-8")
    return str(f)


# --- reading and checking ----------------------------------------------------------------

def test_read_good_file(tmp_path):
    other = ["sand"] + ["ground"] * 8
    f = write(tmp_path, line(), "", line(percept=other, action="up"), line())
    ts = read_transitions(f)
    assert [t.line for t in ts] == [1, 3, 4]
    assert ts[1] == Transition((3, 3), tuple(other), "up", tuple(P9), 3)


@pytest.mark.parametrize("bad,no,what", [
    ('{"shape": [3, 3], "percept": ', 2, "malformed JSON"),
    ('[1, 2]', 2, "expected a JSON object"),
    (line(next=None), 2, "missing key 'next'"),
    (line(action=None), 2, "missing key 'action'"),
    (line(shape=[3]), 2, "field 'shape'"),
    (line(shape=[0, 3]), 2, "field 'shape'"),
    (line(percept=["ground"] * 8), 2, "8 labels, but the shape needs 9"),
    (line(next=["ground"] * 10), 2, "field 'next': 10 labels"),
    (line(percept=[""] + ["ground"] * 8), 2, '"" is not a label'),
    (line(percept=[3] + ["ground"] * 8), 2, "3 is not a label"),
    (line(next=["ground"] * 8 + ["unknown"]), 2, "cell 9: the label \"unknown\" is reserved"),
    (line(next="ground"), 2, "expected a list of 9 labels"),
    (line(action=""), 2, "field 'action': expected an action name"),
    (line(action=7), 2, "field 'action': expected an action name"),
    (line(attributes="carrying"), 2, "field 'attributes'"),
    (line(attributes=["carrying"]), 2, "9 labels, but the shape and 1 attribute needs 10"),
    (line(attributes=["carrying"], percept=["ground"] * 10, next=["ground"] * 10), 2,
     "field 'attributes': ['carrying'] differ from [] on line 1"),
    (line(shape=[1, 9]), 2, "differs from shape [3, 3] on line 1"),
    (line(next=["sand"] + ["ground"] * 8), 2, "contradicts line 1"),
])
def test_every_bad_line_is_named(tmp_path, bad, no, what):
    f = write(tmp_path, line(), bad)
    with pytest.raises(InputError) as e:
        read_transitions(f)
    msg = str(e.value)
    assert msg.startswith(f"{f}:{no}"), msg
    assert what in msg, msg


def test_contradiction_names_both_lines_and_the_cell(tmp_path):
    other = list(P9)
    other[4] = "rock"
    f = write(tmp_path, line(), line(action="up"), line(next=other))
    with pytest.raises(InputError) as e:
        read_transitions(f)
    msg = str(e.value)
    assert msg.startswith(f"{f}:3: contradicts line 1")
    assert "cell 5 is" in msg and "'ground' on line 1 and 'rock' on line 3" in msg


def test_empty_and_missing_files(tmp_path):
    with pytest.raises(InputError, match="no transitions"):
        read_transitions(write(tmp_path, "", "  "))
    with pytest.raises(InputError, match="no such transitions file"):
        read_transitions(tmp_path / "none.jsonl")


def test_next_is_optional_for_prediction(tmp_path):
    f = write(tmp_path, line(next=None))
    assert read_transitions(f, require_next=False)[0].next is None
    with pytest.raises(InputError, match="missing key 'next'"):
        read_transitions(f)


def test_write_then_read(tmp_path):
    rng = random.Random(3)
    ts = []
    for i in range(20):
        p = tuple(rng.choice(LABELS) for _ in range(9))
        a = rng.choice(["up", "down", "left", "right"])
        ts.append(Transition((3, 3), p, a, tuple(torus_step(p, a, 3, 3)), i + 1))
    f = tmp_path / "w.jsonl"
    write_transitions(f, ts)
    assert read_transitions(f) == ts
    assert [p.name for p in tmp_path.iterdir()] == ["w.jsonl"]


def test_learn_bad_input_is_one_line(tmp_path):
    f = write(tmp_path, line(), line(action=""))
    result = CliRunner().invoke(main, ["learn", f, "--out", str(tmp_path / "m.pl")])
    assert result.exit_code == 1
    assert result.output == (f"lead1: error: {f}:2: field 'action': expected an action name "
                             f"(a non-empty string), got \"\"\n")
    assert not (tmp_path / "m.pl").exists()


def test_learn_contradiction_stops_with_both_lines(tmp_path):
    f = write(tmp_path, line(), line(next=["sand"] + ["ground"] * 8))
    result = CliRunner().invoke(main, ["learn", f, "--out", str(tmp_path / "m.pl")])
    assert result.exit_code == 1
    assert "2: contradicts line 1" in result.output
    assert not (tmp_path / "m.pl").exists()


# --- learn and predict end to end (needs the learner, prolog/learner/tree.pl) --------------------

def torus_transitions(n, seed, h=5, w=5):
    rng = random.Random(seed)
    out = []
    for i in range(n):
        p = tuple(rng.choice(LABELS) for _ in range(h * w))
        a = rng.choice(["up", "down", "left", "right"])
        out.append(Transition((h, w), p, a, tuple(torus_step(p, a, h, w)), i + 1))
    return out


@pytest.fixture(scope="module")
def learned(tmp_path_factory):
    """Train and test files of the 5x5 torus law, and a model learned by each order."""
    d = tmp_path_factory.mktemp("learn")
    train, test = d / "train.jsonl", d / "test.jsonl"
    write_transitions(train, torus_transitions(600, seed=11))
    write_transitions(test, torus_transitions(200, seed=12))
    runs = {}
    for search in ("shallowest", "paper"):
        out = d / f"{search}.pl"
        result = CliRunner().invoke(main, ["learn", str(train), "--out", str(out),
                                           "--search", search])
        assert result.exit_code == 0, result.output
        runs[search] = (out, result.output)
    return train, test, runs


def test_learn_reports_and_writes_a_model(learned):
    _, _, runs = learned
    out, log = runs["shallowest"]
    assert "lead1 learn: 600 transitions, 5x5 view" in log
    assert "building 25 trees (max depth 3, search shallowest)" in log
    assert "built 25 of 25 trees in" in log
    assert f"wrote {out}" in log
    assert out.read_text().startswith("%  LEAD1 world model")


@pytest.mark.parametrize("search", ["shallowest", "paper"])
def test_predict_agrees_with_the_model_file_in_plain_swipl(learned, search, tmp_path):
    _, test, runs = learned
    model = runs[search][0]
    result = CliRunner().invoke(main, ["predict", str(model), str(test)])
    assert result.exit_code == 0, result.output
    preds = [json.loads(x)["next"] for x in result.stdout.splitlines()]
    ts = read_transitions(test)
    assert len(preds) == len(ts)
    plain = plain_next(model, [(t.percept, t.action) for t in ts])
    assert plain == preds
    assert "% of next cells right" in result.stderr


def test_shallowest_learns_the_torus_law(learned, tmp_path):
    _, test, runs = learned
    out = tmp_path / "p.jsonl"
    result = CliRunner().invoke(main, ["predict", str(runs["shallowest"][0]), str(test),
                                       "--out", str(out)])
    assert result.exit_code == 0, result.output
    ts = read_transitions(test)
    preds = [json.loads(x)["next"] for x in out.read_text().splitlines()]
    right = sum(p == n for pr, t in zip(preds, ts) for p, n in zip(pr, t.next))
    assert right / (25 * len(ts)) >= 0.99
    assert result.stdout == ""
    # the stderr summary counts the same
    assert f"({right}/{25 * len(ts)})" in result.stderr


def test_predict_without_next_prints_no_accuracy(learned, tmp_path):
    _, test, runs = learned
    ts = read_transitions(test)[:3]
    f = tmp_path / "q.jsonl"
    write_transitions(f, [Transition(t.shape, t.percept, t.action, None) for t in ts])
    result = CliRunner().invoke(main, ["predict", str(runs["paper"][0]), str(f)])
    assert result.exit_code == 0, result.output
    assert len(result.stdout.splitlines()) == 3
    assert result.stderr == ""


def test_predict_refuses_a_shape_mismatch(learned, tmp_path):
    _, _, runs = learned
    f = write(tmp_path, line())
    result = CliRunner().invoke(main, ["predict", str(runs["paper"][0]), f])
    assert result.exit_code == 1
    assert f"{f}:1: field 'shape'" in result.output and "5x5 view" in result.output


def test_world_model_add_update_predict(prolog):
    from lead1.model.world_model import ContradictionError, WorldModel

    m = WorldModel("py_face", (3, 3), search="shallowest")
    ts = torus_transitions(20, seed=5, h=3, w=3)
    assert all(m.add(t.percept, t.action, t.next) for t in ts)
    assert m.add(ts[0].percept, ts[0].action, ts[0].next) is False
    with pytest.raises(ContradictionError):
        m.add(ts[0].percept, ts[0].action, tuple(reversed(ts[0].next)))
    m.learn()
    st = m.stats()
    assert st["transitions"] == 20 and st["trees"] + len(st["without_tree"]) == 9
    assert st["learner"]["op"] == "learn"
    # a new transition: update rebuilds exactly the cells that mispredicted it
    new = torus_transitions(400, seed=6, h=3, w=3)
    for t in new:
        before = m.predict(t.percept, t.action)
        if before != list(t.next):
            wrong = [i for i, (b, n) in enumerate(zip(before, t.next)) if b != n]
            rebuilt = m.update(t.percept, t.action, t.next)
            assert sorted(rebuilt) == wrong
            assert m.predict(t.percept, t.action) == list(t.next)
            break
    else:
        pytest.fail("the model predicted everything: no update exercised")
    # one call for several actions answers as one call each
    t = new[0]
    acts = ["up", "right", "down", "left"]
    assert m.predict_actions(t.percept, acts) == [m.predict(t.percept, a) for a in acts]
    m.clear()
    assert m.stats()["transitions"] == 0 and m.stats()["trees"] == 0


def test_learn_says_which_cells_have_no_tree(learned, tmp_path):
    train, test, _ = learned
    out = tmp_path / "budget.pl"
    result = CliRunner().invoke(main, ["learn", str(train), "--out", str(out), "--node-budget", "1"])
    assert result.exit_code == 0, result.output
    assert "the search budget ran out for 25 cells (1-25)" in result.stderr
    shallow = CliRunner().invoke(main, ["learn", str(train), "--out", str(out), "--max-depth", "1"])
    assert "no consistent tree within depth 1 for 25 cells (1-25)" in shallow.stderr
    pred = CliRunner().invoke(main, ["predict", str(out), str(test)])
    assert json.loads(pred.stdout.splitlines()[0]) == {"next": [None] * 25}
    assert "0/200 percepts exact" in pred.stderr


def test_learn_rejects_a_bad_search(tmp_path):
    f = write(tmp_path, line())
    result = CliRunner().invoke(main, ["learn", f, "--out", str(tmp_path / "m.pl"),
                                       "--search", "fastest"])
    assert result.exit_code == 2 and "fastest" in result.output


def test_a_loaded_model_updates_with_its_own_options(prolog, learned):
    """update() after load() rebuilds with the WorldModel's search order, not a default."""
    from lead1.model.world_model import WorldModel

    _, _, runs = learned
    m = WorldModel("loaded_opts", (5, 5), search="shallowest", node_budget=500)
    m.load(runs["paper"][0])
    r = prolog.query_once("findall(_K-_V, tree:model_option(M, _K, _V), _L), "
                          "format(string(S), '~q', [_L])", {"M": "loaded_opts"})
    assert "search-shallowest" in r["S"] and "node_budget-500" in r["S"]
