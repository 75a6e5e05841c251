"""Boolean networks (lead1/networks/, docs/networks.md): reading .bnet and .net, lead1 bnet,
learn --max-depth auto, rules show (text and --format bnet, read back by PyBoolNet) and
rules diff of a network and its mutant.

The networks here are made for the tests (PyLFIT's benchmark files are GPL-3.0 and stay
out of the repository; benchmarks/bench_lfit.py reads them from a directory).
"""
from __future__ import annotations

import itertools
import json
import subprocess
import sys

import numpy as np
import pytest
from pyboolnet.file_exchange import bnet2primes
from pyboolnet.state_transition_graphs import successor_synchronous

from lead1.errors import InputError
from lead1.model.vocabulary import Vocabulary
from lead1.model.world_model import WorldModel
from lead1.networks.bnet import (LABELS, STEP, all_states, parse_bnet, parse_net, read_network,
                                 sample_states)

# a depends on the parity of four variables: its smallest tree has depth 4 (after three
# tests the rest is e or !e, and !e is no copy), so MaxDepth 3 leaves it without one
TOY = """\
targets, factors
# a toy network for the tests
a, (b & !c | !b & c) & !(d & !e | !d & e) | !(b & !c | !b & c) & (d & !e | !d & e)
b, !a
c, a | b
d, d
e, !(c & d) | f
f, 0
"""
MUTANT = TOY.replace("c, a | b", "c, a & b")

NET = """\
# a BooleNet file: x = !y, y = x & z, z = 0
.v 3
# 1 = x
# 2 = y/2
# 3 = z
.n 1 1 2
0 1

.n 2 2 1 3
11 1

.n 3 0
"""


def lead1_process(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "lead1.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=300, cwd=cwd)


def pyboolnet_step(primes, names, state):
    s = successor_synchronous(primes, dict(zip(names, map(int, state))))
    return [s[n] for n in names]


# --- reading ----------------------------------------------------------------------------

def test_bnet_steps_equal_pyboolnets_on_every_state(tmp_path):
    f = tmp_path / "toy.bnet"
    f.write_text(TOY)
    net = read_network(f)
    assert net.names == ("a", "b", "c", "d", "e", "f")
    primes = bnet2primes(str(f))
    states = all_states(net.size)
    ours = net.step(states).astype(int).tolist()
    assert ours == [pyboolnet_step(primes, net.names, s) for s in states]


def test_net_reads_as_the_bnet_it_encodes():
    net = parse_net(NET)
    assert net.names == ("x", "y_2", "z")
    same = parse_bnet("x, !y_2\ny_2, x & z\nz, 0\n")
    states = all_states(3)
    assert (net.step(states) == same.step(states)).all()
    assert net.step(np.array([[True, False, True]])).tolist() == [[True, True, False]]


@pytest.mark.parametrize("text,line,what", [
    ("a, b\nb, a & (c\n", 2, "'c' is no variable"),
    ("a, b\nb, a & (a\n", 2, "a '(' without its ')'"),
    ("a, b\nb a\n", 2, "expected 'name, expression'"),
    ("a, a\nb, a\na, !b\n", 3, "a second function for a (the first is on line 1)"),
    ("a, a &\n", 1, "the expression ends too early"),
    ("a-1, a\n", 1, "is not a variable name"),
])
def test_bad_bnet_is_one_line_naming_file_and_line(tmp_path, text, line, what):
    f = tmp_path / "bad.bnet"
    f.write_text(text)
    with pytest.raises(InputError) as e:
        read_network(f)
    assert str(e.value).startswith(f"{f}:{line}: ") and what in str(e.value)
    proc = lead1_process("bnet", f, "--out", tmp_path / "t.jsonl")
    assert proc.returncode == 1
    assert proc.stderr.splitlines() == [proc.stderr.strip()]
    assert proc.stderr.startswith(f"lead1: error: {f}:{line}: ")
    assert not (tmp_path / "t.jsonl").exists()


@pytest.mark.parametrize("text,line,what", [
    (NET.replace("0 1\n", "0x 1\n"), 7, "expected a row of 1 of 0/1/-"),
    (NET.replace(".n 2 2 1 3", ".n 2 2 1 7"), 9, "regulator 7 is not one of 1..3"),
    (NET.replace(".n 3 0", ".n 3 1"), 12, "1 regulators announced, 0 listed"),
    (NET.replace(".v 3", ".v 4"), None, "no '.n' line for node 4"),
])
def test_bad_net_names_the_line(tmp_path, text, line, what):
    f = tmp_path / "bad.net"
    f.write_text(text)
    prefix = f"{f}:{line}: " if line else f"{f}: "
    with pytest.raises(InputError) as e:
        read_network(f)
    assert str(e.value).startswith(prefix) and what in str(e.value)


# --- lead1 bnet -------------------------------------------------------------------------

def test_bnet_command_writes_every_state(tmp_path):
    f = tmp_path / "toy.bnet"
    f.write_text(TOY)
    out = tmp_path / "t.jsonl"
    proc = lead1_process("bnet", f, "--out", out)
    assert proc.returncode == 0, proc.stderr
    rows = [json.loads(x) for x in out.read_text().splitlines()]
    assert len(rows) == 64
    assert {tuple(r["percept"]) for r in rows} == {tuple(s) for s in
                                                   itertools.product(LABELS, repeat=6)}
    r = rows[0]
    assert r["shape"] == [0, 0] and r["attributes"] == list("abcdef") and r["action"] == STEP
    net = read_network(f)
    for r in rows:
        state = np.array([[v == "1" for v in r["percept"]]])
        assert r["next"] == ["1" if b else "0" for b in net.step(state)[0]]


def test_bnet_sample_is_seeded_and_distinct(tmp_path):
    f = tmp_path / "toy.bnet"
    f.write_text(TOY)
    outs = []
    for seed, name in ((3, "a"), (3, "b"), (4, "c")):
        out = tmp_path / f"{name}.jsonl"
        assert lead1_process("bnet", f, "--out", out, "--states", 20, "--seed", seed).returncode == 0
        outs.append(out.read_text())
    assert outs[0] == outs[1] and outs[0] != outs[2]
    percepts = [tuple(json.loads(x)["percept"]) for x in outs[0].splitlines()]
    assert len(percepts) == 20 == len(set(percepts))
    with pytest.raises(InputError, match="only 2\\^6 = 64 states"):
        sample_states(6, 65, 0)


# --- learning: the depth from the data --------------------------------------------------

def _toy_transitions(tmp_path, text=TOY, name="toy"):
    f = tmp_path / f"{name}.bnet"
    f.write_text(text)
    out = tmp_path / f"{name}.jsonl"
    assert lead1_process("bnet", f, "--out", out).returncode == 0
    return f, out


def test_learn_defaults_to_auto_depth_for_a_network(tmp_path):
    _, t = _toy_transitions(tmp_path)
    proc = lead1_process("learn", t, "--out", tmp_path / "m.pl")
    assert proc.returncode == 0, proc.stderr
    assert "(max depth auto, search paper)" in proc.stderr
    assert "built 6 of 6 trees" in proc.stderr
    # a network's percept is its variables alone: no grid, not a "0x0 view"
    assert "64 transitions, no grid, 6 attributes, 1 actions" in proc.stderr
    header = (tmp_path / "m.pl").read_text().split("\n\n")[0]
    assert "%  No grid: a percept is the 6 attributes below, cells 1..6." in header
    assert "View:" not in header and "agent" not in header
    proc = lead1_process("learn", t, "--out", tmp_path / "m3.pl", "--max-depth", "3")
    assert "no consistent tree within depth 3 for 1 cells (1)" in proc.stderr
    proc = lead1_process("learn", t, "--out", tmp_path / "x.pl", "--max-depth", "deep")
    assert proc.returncode == 2 and "'deep' is neither an integer >= 0 nor 'auto'" in proc.stderr


def test_auto_with_a_budget_keeps_the_tree_found(tmp_path):
    """--max-depth auto with a node budget: a cell whose budget runs out after a tree
    was found keeps that tree (said on stderr), where it used to keep none; the tree
    is still consistent with every transition (checked by predicting them)."""
    _, t = _toy_transitions(tmp_path)
    m = tmp_path / "m.pl"
    proc = lead1_process("learn", t, "--out", m, "--node-budget", 30)
    assert proc.returncode == 0, proc.stderr
    assert "built 6 of 6 trees" in proc.stderr
    assert ("the search budget ran out before the smallest depth was proved for 1 cells "
            "(1): they keep a consistent tree (the search's, or a greedy one)") in proc.stderr
    proc = lead1_process("learn", t, "--out", tmp_path / "m10.pl", "--node-budget", 10)
    assert "the search budget ran out for 1 cells (1): they keep no tree" in proc.stderr
    proc = lead1_process("predict", m, t, "--out", tmp_path / "p.jsonl")
    assert proc.returncode == 0, proc.stderr
    assert "64/64 percepts exact (100.0%), 0 cells without a prediction" in proc.stderr


def _depth(t) -> int:
    if t[0] != "split":
        return 0
    return 1 + max([_depth(s) for _, s in t[3]] + [_depth(t[4]) if t[4] != "none" else 0])


@pytest.mark.parametrize("search", ["paper", "shallowest"])
def test_auto_depth_is_each_cells_smallest(prolog, search):
    net = parse_bnet(TOY)
    states = all_states(net.size)
    p = [["1" if b else "0" for b in s] for s in states]
    q = [["1" if b else "0" for b in s] for s in net.step(states)]
    vocab = Vocabulary((0, 0), (STEP,), LABELS, net.names)

    def learn(depth):
        m = WorldModel("test_auto", vocab, max_depth=depth, search=search)
        m.add_many((a, STEP, b) for a, b in zip(p, q))
        m.learn()
        return m.trees()

    auto = learn("auto")
    assert sorted(auto) == list(range(1, 7))
    depths = {c: _depth(t) for c, t in auto.items()}
    assert depths[1] == 4
    for d in sorted(set(depths.values())):
        at_d = learn(d)
        for c, dc in depths.items():
            if dc == d:
                if search == "paper":   # exactly the search with that MaxDepth
                    assert at_d[c] == auto[c]
                if d > 0:
                    assert c not in learn(d - 1)
    if search != "paper":
        # the shallowest orders deepen by themselves: auto is their search with a bound
        # of every attribute (the six variables and the action), however the learner
        # brackets the depth
        assert learn(7) == auto


# --- rules show and diff ----------------------------------------------------------------

def test_rules_show_reads_update_functions(tmp_path):
    _, t = _toy_transitions(tmp_path)
    m = tmp_path / "m.pl"
    assert lead1_process("learn", t, "--out", m).returncode == 0
    proc = lead1_process("rules", "show", m)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0] == (f"{m}: a Boolean network of 6 variables, updated synchronously "
                        f"(action step); 6 of 6 have a learned function")
    body = [x.split("  (")[0].strip() for x in lines[2:]]
    assert body[1:] == ["b = !a", "c = a | b", "d = d", "e = !c | !d | f", "f = 0"]
    assert body[0].startswith("a = ") and body[0].count("|") == 7   # parity: 8 products
    assert "(depth 4, " in lines[2]


def test_rules_show_bnet_is_read_by_pyboolnet_and_is_the_true_network(tmp_path):
    f, t = _toy_transitions(tmp_path)
    for search in ("paper", "shallowest"):
        m = tmp_path / f"{search}.pl"
        assert lead1_process("learn", t, "--out", m, "--search", search).returncode == 0
        proc = lead1_process("rules", "show", m, "--format", "bnet")
        assert proc.returncode == 0, proc.stderr
        learned = tmp_path / f"{search}.bnet"
        learned.write_text(proc.stdout)
        primes, truth = bnet2primes(str(learned)), bnet2primes(str(f))
        names = read_network(f).names
        assert sorted(primes) == sorted(names)
        for s in itertools.product((0, 1), repeat=len(names)):
            assert pyboolnet_step(primes, names, s) == pyboolnet_step(truth, names, s)


def test_rules_show_bnet_refuses_a_partial_network_and_a_grid_model(tmp_path):
    _, t = _toy_transitions(tmp_path)
    m = tmp_path / "m3.pl"
    lead1_process("learn", t, "--out", m, "--max-depth", "3")
    proc = lead1_process("rules", "show", m, "--format", "bnet")
    assert proc.returncode == 1 and proc.stdout == ""
    assert proc.stderr.strip() == (f"lead1: error: {m}: no update function for a on every state "
                                   f"(no tree, or no prediction somewhere): a .bnet file needs "
                                   f"one; learn with --max-depth auto from more transitions")
    assert "a = ? (no tree: no prediction)" in lead1_process("rules", "show", m).stdout


def test_rules_diff_names_the_changed_function(tmp_path):
    _, t = _toy_transitions(tmp_path)
    _, tm = _toy_transitions(tmp_path, MUTANT, "mutant")
    a, b = tmp_path / "a.pl", tmp_path / "b.pl"
    assert lead1_process("learn", t, "--out", a).returncode == 0
    assert lead1_process("learn", tm, "--out", b).returncode == 0
    proc = lead1_process("rules", "diff", a, b)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0] == f"{a} vs {b}: 6 update functions: 5 identical, 1 different"
    assert lines[1].startswith(f"  c: {a} c = a | b; {b} c = a & b; at a=")
    assert lines[2] == "  identical: a, b, d, e, f"


def test_auto_depth_holds_in_updates(prolog):
    """An agent's model rebuilt transition by transition deepens as a full learn does."""
    net = parse_bnet(TOY)
    states = all_states(net.size)
    p = [["1" if b else "0" for b in s] for s in states]
    q = [["1" if b else "0" for b in s] for s in net.step(states)]
    m = WorldModel("test_auto_update", Vocabulary((0, 0), (STEP,), LABELS, net.names),
                   max_depth="auto")
    m.add_many((a, STEP, b) for a, b in zip(p[:10], q[:10]))
    m.learn()
    for a, b in zip(p[10:], q[10:]):
        m.update(a, STEP, b)
    assert all(m.predict(a, STEP) == b for a, b in zip(p, q))
    with pytest.raises(InputError, match="max_depth: expected an integer >= 0 or 'auto'"):
        WorldModel("test_auto_bad", Vocabulary((0, 0), (STEP,), LABELS, net.names),
                   max_depth="deep")
