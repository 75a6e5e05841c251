"""The induced goal test (lead1.model.goal_test over prolog/goal.pl) on percepts of random worlds.

The agent meets percepts along random walks in random 5x5 torus worlds (six labels,
obstacle fraction 0.3) and is rewarded iff it is next to a tree
(docs/reconstruction.md#goals-and-epochs); the goal test induced from those pairs must
agree with that predicate on unseen random percepts.
"""
from __future__ import annotations

import subprocess

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import swipl_exe
from lead1.errors import InputError, Lead1Error
from lead1.model.goal_test import GoalTest
from lead1.envs.world import ACTIONS, World, random_layout

_SAVE = "lead1_api:save_model(M, F)"


def random_world(rng, size=5, topology="torus", view="egocentric"):
    return World(random_layout(rng, size, 0.3), topology=topology, view=view)


def walk_pairs(rng, worlds, steps, label="tree", **kw):
    """<percept, reward> pairs met on random walks: `steps` steps in each of `worlds` worlds."""
    pairs = []
    for _ in range(worlds):
        w = random_world(rng, **kw)
        free = w.passable_cells()
        pos = free[rng.integers(len(free))]
        for _ in range(steps):
            pairs.append((w.percept(pos), int(w.next_to(pos, label))))
            pos = w.step(pos, ACTIONS[rng.integers(len(ACTIONS))])
    return pairs


def unseen(rng, n, label="tree", **kw):
    """n random (percept, truth) pairs, each from a fresh world and a random free cell."""
    out = []
    while len(out) < n:
        w = random_world(rng, **kw)
        free = w.passable_cells()
        pos = free[rng.integers(len(free))]
        out.append((w.percept(pos), w.next_to(pos, label)))
    return out


def learn(name, pairs, shape=(5, 5)):
    gt = GoalTest(name, shape)
    gt.clear()
    for p, r in pairs:
        gt.add(p, r)
    return gt


@pytest.mark.parametrize("topology,view,shape", [
    ("torus", "egocentric", (5, 5)),
    ("torus", "allocentric", (5, 5)),
    ("bounded", "egocentric", (9, 9)),
])
def test_next_to_tree_is_induced_from_random_walks(prolog, topology, view, shape):
    rng = np.random.default_rng(5)
    pairs = walk_pairs(rng, worlds=15, steps=20, topology=topology, view=view)   # 300 states
    assert 0 < sum(r for _, r in pairs) < len(pairs)
    gt = learn(f"walk_{topology}_{view}", pairs, shape)
    assert gt.induce() is True
    assert gt.rule() == "goal(P) :- near(P, tree, 1)."
    # consistent with every stored pair
    assert all(gt.holds(p) == bool(r) for p, r in pairs)
    test = unseen(np.random.default_rng(6), 1000, topology=topology, view=view)
    assert sum(t for _, t in test) > 100
    wrong = [p for p, t in test if gt.holds(p) != t]
    assert wrong == []


def test_observe_as_the_agent_does(prolog):
    # the agent hands every pair to observe(); it re-induces only on a disagreement
    rng = np.random.default_rng(14)
    pairs = walk_pairs(rng, worlds=20, steps=20)
    gt = GoalTest("observe", (5, 5))
    gt.clear()
    induced = [gt.observe(p, r) for p, r in pairs]
    first = next(i for i, (_, r) in enumerate(pairs) if r == 1)
    assert not any(induced[:first]) and induced[first]
    assert 1 <= sum(induced) <= 10
    assert gt.rule() == "goal(P) :- near(P, tree, 1)."
    assert all(gt.holds(p) == bool(r) for p, r in pairs)


def test_no_goal_test_before_the_first_reward(prolog):
    rng = np.random.default_rng(7)
    pairs = [pr for pr in walk_pairs(rng, worlds=5, steps=20) if pr[1] == 0]
    gt = learn("no_reward", pairs)
    assert gt.induce() is False
    assert gt.rule() is None
    assert not gt.holds(pairs[0][0])


def test_false_positive_becomes_a_negative_and_the_test_is_refined(prolog):
    # Rewards from "next to a tree", but the agent has only met positives that are also
    # next to a flower, and negatives next to neither: "near a flower" is learned first.
    rng = np.random.default_rng(8)
    seen = []
    for p, r in walk_pairs(rng, worlds=40, steps=20):
        ring = [p[i] for i in (7, 11, 13, 17)]           # the 4 neighbours in a 5x5 view
        if (r == 1) == ("flower" in ring):
            seen.append((p, r))
    assert sum(r for _, r in seen[:150]) >= 3
    gt = learn("refine", seen[:150])
    assert gt.induce()
    first = gt.rule()
    assert first == "goal(P) :- near(P, flower, 1)."
    # the agent meets a state that passes the test but is not rewarded
    false_pos = next(p for p, t in unseen(np.random.default_rng(9), 500)
                     if gt.holds(p) and not t)
    assert gt.add(false_pos, 0) is True
    assert gt.induce()
    assert not gt.holds(false_pos)
    assert gt.rule() != first
    assert all(gt.holds(p) == bool(r) for p, r in seen[:150])


def test_emitted_clauses_load_in_plain_swipl_and_agree(prolog, tmp_path):
    rng = np.random.default_rng(10)
    pairs = walk_pairs(rng, worlds=30, steps=20)
    # a disjunction: next to a tree, or a rock right above and no water within 1
    ring = (7, 11, 12, 13, 17)
    pairs = [(p, int(r or (p[7] == "rock" and all(p[i] != "water" for i in ring))))
             for p, r in pairs]
    gt = learn("plain", pairs)
    assert gt.induce()
    assert gt.rule() == ("goal(P) :- none_within(P, water, 1), at(P, -1, 0, rock).\n"
                         "goal(P) :- near(P, tree, 1).")
    model = tmp_path / "goal_model.pl"
    prolog.query_once(_SAVE, {"M": "plain", "F": str(model)})
    test = [p for p, _ in unseen(np.random.default_rng(11), 300)] + [p for p, _ in pairs]
    facts = tmp_path / "percepts.pl"
    facts.write_text("".join(
        f"p({i}, [{', '.join(repr(c) for c in p)}]).\n" for i, p in enumerate(test)))
    goal = (f"consult('{model}'), consult('{facts}'), "
            "forall(p(I, P), ( goal(P) -> format('~d 1~n', [I]) ; format('~d 0~n', [I]) ))")
    out = subprocess.run([swipl_exe(), "-q", "-g", goal, "-t", "halt"], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "Warning" not in out.stderr and "error" not in out.stderr.lower(), out.stderr
    plain = dict(tuple(map(int, line.split())) for line in out.stdout.split("\n") if line)
    assert len(plain) == len(test)
    assert [plain[i] == 1 for i in range(len(test))] == [gt.holds(p) for p in test]
    assert 0 < sum(plain.values()) < len(test)


_LABELS = ("ground", "tree", "rock")


@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.dictionaries(st.tuples(*[st.sampled_from(_LABELS)] * 9), st.integers(0, 1),
                       min_size=1, max_size=60))
def test_any_labelling_gets_a_consistent_test(prolog, pairs):
    # arbitrary rewards need long disjunctions: the greedy cover must still fit every pair
    gt = learn("any", pairs.items(), (3, 3))
    found = gt.induce()
    assert found == any(pairs.values())
    for p, r in pairs.items():
        assert gt.holds(p) == (found and bool(r))


def test_identical_pairs_are_stored_once(prolog):
    rng = np.random.default_rng(12)
    (p, r), = walk_pairs(rng, worlds=1, steps=1)
    gt = learn("once", [])
    assert gt.add(p, r) is True
    assert gt.add(p, r) is False
    assert gt.counts() == ((1, 0) if r else (0, 1))


def test_contradictory_pair_is_an_error_naming_the_percept(prolog):
    # one InputError in labels (the agent's cell and the one above it), no Prolog term
    rng = np.random.default_rng(13)
    (p, r), = walk_pairs(rng, worlds=1, steps=1)
    gt = learn("contra", [(p, r)])
    with pytest.raises(InputError) as e:
        gt.add(p, 1 - r)
    msg = str(e.value)
    assert msg.startswith("contradictory rewards: ")
    assert f"given reward {r} before is given reward {1 - r} now" in msg
    assert f"row 3 col 3, shows {p[12]}, the cell above it {p[7]}" in msg
    assert "[" not in msg and "error(" not in msg


@pytest.mark.parametrize("percept,reward,field", [
    (("ground",) * 24, 0, "percept"),
    (("ground",) * 26, 1, "percept"),
    (("ground",) * 24 + (3,), 1, "percept"),
    (("ground",) * 25, 2, "reward"),
    (("ground",) * 25, True, "reward"),
    (("ground",) * 25, "1", "reward"),
])
def test_bad_input_is_one_clear_error(prolog, percept, reward, field):
    gt = GoalTest("bad", (5, 5))
    with pytest.raises(InputError) as e:
        gt.add(percept, reward)
    assert f"'{field}'" in str(e.value)


def test_wrong_length_reaches_prolog_as_an_error_too(prolog):
    gt = GoalTest("bad_len", (5, 5))
    gt.add(("ground",) * 24 + ("tree",), 1)
    gt.add(("ground",) * 25, 0)
    assert gt.induce()
    with pytest.raises(Lead1Error, match="25 cells"):
        gt.holds(("ground",) * 9)


@pytest.mark.parametrize("shape", [(0, 5), (5,), "5x5", (5, -1)])
def test_bad_shape(prolog, shape):
    with pytest.raises(InputError, match="shape"):
        GoalTest("bad_shape", shape)


def test_reads_attribute_names_the_attributes_the_goal_test_asks():
    from lead1.envs.missions import MISSION_ATTRIBUTES
    from lead1.model.goal_test import GoalTest
    from lead1.model.vocabulary import Vocabulary

    v = Vocabulary((3, 3), ("forward", "done"),
                   ("empty", "wall", "none", "go_to", "door", "red", "door_red_closed",
                    "forward", "done"), MISSION_ATTRIBUTES + ("last_action",))
    gt = GoalTest("reads_attr", v)
    try:
        assert not gt.reads_attribute("last_action")          # no goal test yet
        grid = ["empty"] * 9
        slots = ["go_to", "red", "door", "none", "none", "none"]
        gt.observe(grid + slots + ["done"], 1)
        gt.observe(grid + slots + ["forward"], 0)
        assert gt.rule() == "goal(P) :- attr(P, last_action, done)."
        assert gt.reads_attribute("last_action")
        assert not gt.reads_attribute("mission_colour")
    finally:
        gt.clear()


def _view3(**cells):
    """A 3x3 egocentric percept, ground but the given cells (1-based: c2 above the agent,
    c9 the corner below right)."""
    p = ["ground"] * 9
    for k, label in cells.items():
        p[int(k[1:]) - 1] = label
    return p


def _induced(test, pairs):
    test.clear()
    for p, r in pairs:
        test.add(p, r)
    test.induce()
    return test.rule()


def test_bounds_widest_goal_and_narrowest_failure(prolog):
    # the goal: a rock anywhere; the one positive had it in the corner (distance 2)
    goal_pairs = [(_view3(c2="tree", c9="rock"), 1), (_view3(), 0), (_view3(c2="tree"), 0)]
    # the failure: no rock anywhere; the one negative had a rock beside the agent
    fail_pairs = [(_view3(c2="tree"), 1), (_view3(c6="tree"), 1),
                  (_view3(c4="rock", c2="tree"), 0)]
    first = GoalTest("bounds_first", (3, 3))
    widest = GoalTest("bounds_widest", (3, 3), bounds="widest")
    narrowest = GoalTest("bounds_narrowest", (3, 3), bounds="narrowest")
    try:
        assert _induced(first, goal_pairs) == "goal(P) :- near(P, rock, 2)."
        assert _induced(widest, goal_pairs) == "goal(P) :- within(P, rock, 2)."
        assert widest.holds(_view3(c4="rock")) and not first.holds(_view3(c4="rock"))
        assert _induced(first, fail_pairs) == "goal(P) :- none_within(P, rock, 1)."
        assert _induced(narrowest, fail_pairs) == "goal(P) :- none_within(P, rock, 2)."
        corner = _view3(c2="tree", c9="rock")
        assert first.holds(corner) and not narrowest.holds(corner)
    finally:
        for t in (first, widest, narrowest):
            t.clear()


def test_bad_bounds(prolog):
    with pytest.raises(InputError, match="field 'bounds'"):
        GoalTest("bad_bounds", (3, 3), bounds="wide")


def test_agent_test_bounds_optimistic_bounds_its_goal_and_failure_tests(prolog):
    from lead1.runs.trial import make_agent

    fail_pairs = [(_view3(c2="tree"), 1), (_view3(c6="tree"), 1),
                  (_view3(c4="rock", c2="tree"), 0)]
    goal_pairs = [(_view3(c2="tree", c9="rock"), 1), (_view3(), 0), (_view3(c2="tree"), 0)]
    rules = {}
    for bounds in ("first", "optimistic"):
        agent = make_agent("lead1", None, 0, {"test_bounds": bounds})
        try:
            agent._ensure_model((3, 3))
            rules[bounds] = (_induced(agent.goaltest, goal_pairs),
                             _induced(agent.failtest, fail_pairs))
        finally:
            agent.close()
    assert rules["first"] == ("goal(P) :- near(P, rock, 2).",
                              "goal(P) :- none_within(P, rock, 1).")
    assert rules["optimistic"] == ("goal(P) :- within(P, rock, 2).",
                              "goal(P) :- none_within(P, rock, 2).")
