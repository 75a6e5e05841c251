"""The world-model learner through the bridge: consistency, transfer, updates, errors.

The paper-figure and reference-implementation tests are plunit (prolog/tests/tree.plt);
these check what the Python side relies on, on data from real grid worlds.
"""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from lead1.errors import PrologError
from lead1.envs.walks import every_transition, random_walks
from lead1.envs.world import ACTIONS

MODEL = "t_test_tree"


def walk(rng, size, n_layouts, n):
    """n random-walk transitions over n_layouts random layouts, as [percept, action, next]."""
    return [[list(p), a, list(q)] for p, a, q in random_walks(rng, size, n, n_layouts)]


def fresh(prolog, triples, model=MODEL):
    prolog.query_once("experience:clear_experience(M), tree:clear_model(M)", {"M": model})
    if triples:
        prolog.query_once("experience:add_transitions(M, T, _)", {"M": model, "T": triples})


def learn(prolog, search, model=MODEL, **opts):
    prolog.query_once("tree:learn_model(M, [search(S), max_depth(D)])",
                      {"M": model, "S": search, "D": opts.get("max_depth", 3)})
    return prolog.query_once("tree:model_stats(M, D)", {"M": model})["D"]


def predict(prolog, queries, model=MODEL):
    return prolog.query_once("tree:predict_percepts(M, Q, N)", {"M": model, "Q": queries})["N"]


def accuracy(pred, truth):
    cells = sum(a == b for p, t in zip(pred, truth) for a, b in zip(p, t))
    total = sum(len(t) for t in truth)
    exact = sum(p == t for p, t in zip(pred, truth))
    return cells / total, exact / len(truth)


# -- consistency: every tree agrees with every stored instance ------------------------------
LABELS = ["p", "q", "r"]


@st.composite
def transition_sets(draw):
    """Random percepts of 4 cells; every next cell a fixed rule of the percept and action
    (a copy, a constant, or a test on one cell), so that the data are deterministic."""
    n = 4
    rules = [draw(st.tuples(st.sampled_from(["copy", "const", "test"]),
                            st.integers(0, n - 1), st.sampled_from(LABELS),
                            st.sampled_from(ACTIONS)))
             for _ in range(n)]
    percepts = draw(st.lists(st.lists(st.sampled_from(LABELS), min_size=n, max_size=n),
                             min_size=1, max_size=30))
    actions = draw(st.lists(st.sampled_from(ACTIONS), min_size=len(percepts),
                            max_size=len(percepts)))
    out = []
    for p, a in zip(percepts, actions):
        nxt = []
        for kind, j, lab, act in rules:
            if kind == "copy":
                nxt.append(p[j])
            elif kind == "const":
                nxt.append(lab)
            else:
                nxt.append(lab if (p[j] == lab) == (a == act) else p[j])
        out.append([p, a, nxt])
    return out


@settings(max_examples=40, deadline=None)
@given(transition_sets(), st.sampled_from(["paper", "shallowest", "shallowest_plain"]))
def test_every_tree_consistent_with_every_instance(prolog, triples, search):
    fresh(prolog, triples)
    stats = learn(prolog, search)
    stored = prolog.query_once("experience:experience_triples(M, T)", {"M": MODEL})["T"]
    pred = predict(prolog, [[p, a] for p, a, _ in stored])
    treeless = set(stats["failed"]) | set(stats["exhausted"])
    for (_, _, nxt), got in zip(stored, pred):
        for cell, (want, have) in enumerate(zip(nxt, got), start=1):
            if cell in treeless:
                assert have == "unknown"
            else:
                assert have == want
    assert prolog.query_once("tree:model_consistent(M, V)", {"M": MODEL})["V"] == []


def test_identical_triples_stored_once_through_bridge(prolog):
    t = [["p", "q"], "up", ["q", "q"]]
    fresh(prolog, [t, t, t])
    assert prolog.query_once("experience:transition_count(M, N)", {"M": MODEL})["N"] == 1


def test_contradiction_is_an_error_naming_both_nexts(prolog):
    fresh(prolog, [[["p", "q"], "up", ["q", "q"]]])
    with pytest.raises(PrologError, match="contradictory") as e:
        prolog.query_once("experience:add_transition(M, P, A, N, _)",
                          {"M": MODEL, "P": ["p", "q"], "A": "up", "N": ["p", "q"]})
    assert "[q,q]" in str(e.value) and "[p,q]" in str(e.value)


# -- transfer to unseen layouts -----------------------------------------------------------
@pytest.fixture(scope="module")
def data5():
    """The issue's protocol: random walks in 4 random 5x5 layouts (600 and 1500
    transitions), tested on every transition of 5 unseen layouts."""
    train600 = walk(np.random.default_rng(20261213), 5, 4, 600)
    train1500 = walk(np.random.default_rng(20261214), 5, 4, 1500)
    queries, truth = every_transition(np.random.default_rng(7), 5, 5)
    return train600, train1500, queries, truth


def test_shallowest_transfers_from_600_transitions(prolog, data5):
    train, _, queries, truth = data5
    fresh(prolog, train)
    stats = learn(prolog, "shallowest")
    assert stats["failed"] == [] and stats["trees"] == 25
    cells, _ = accuracy(predict(prolog, queries), truth)
    assert cells >= 0.99


def test_shallowest_exact_from_1500_transitions(prolog, data5):
    _, train, queries, truth = data5
    fresh(prolog, train)
    learn(prolog, "shallowest")
    assert accuracy(predict(prolog, queries), truth) == (1.0, 1.0)


def test_paper_order_fits_the_layouts_not_the_law(prolog, data5):
    """The first tree in U order is consistent with the data but transfers badly: the
    reason `shallowest` exists. Both stay exact on the training data."""
    train, _, queries, truth = data5
    fresh(prolog, train)
    learn(prolog, "paper")
    paper_cells, _ = accuracy(predict(prolog, queries), truth)
    assert prolog.query_once("tree:model_consistent(M, V)", {"M": MODEL})["V"] == []
    learn(prolog, "shallowest")
    shallow_cells, _ = accuracy(predict(prolog, queries), truth)
    assert paper_cells < 0.9 < shallow_cells


# -- incremental updates ------------------------------------------------------------------
@pytest.mark.parametrize("search", ["paper", "shallowest"])
def test_update_rebuilds_only_mispredicting_cells(prolog, search):
    rng = np.random.default_rng(5)
    train = walk(rng, 5, 2, 200)
    new = walk(rng, 5, 1, 60)
    fresh(prolog, train)
    learn(prolog, search)
    for p, a, n in new:
        before = predict(prolog, [[p, a]])[0]
        wrong = [c for c, (x, y) in enumerate(zip(before, n), start=1) if x != y]
        r = prolog.query_once("tree:update_model(M, P, A, N, R)",
                              {"M": MODEL, "P": p, "A": a, "N": n})
        known = prolog.query_once("tree:model_stats(M, D)", {"M": MODEL})["D"]["failed"]
        assert r["R"] == [c for c in wrong if c not in known]
        assert predict(prolog, [[p, a]])[0] == [
            "unknown" if c in known else lab for c, lab in enumerate(n, start=1)]
    assert prolog.query_once("tree:model_consistent(M, V)", {"M": MODEL})["V"] == []


# every update's rebuilt trees against a full rebuild from the same instances
_Q_UPDATE_VS_FULL = (
    "tree:update_model(M, P, A, N, R), experience:experience_triples(M, _T), "
    "experience:clear_experience(F), tree:clear_model(F), experience:add_transitions(F, _T, _), "
    "tree:learn_model(F, [search(S)]), "
    "findall(_C, ( member(_C, R), "
    "             ( tree:searched_tree(M, _C, _T1) -> true ; _T1 = none ), "
    "             ( tree:searched_tree(F, _C, _T2) -> true ; _T2 = none ), _T1 \\== _T2 ), Bad)")


@pytest.mark.parametrize("search", ["paper", "shallowest"])
def test_agent_like_updates_build_the_trees_a_full_rebuild_does(prolog, search):
    # as the agent learns: from no instance, one update per step, a new layout every 25
    # steps (the reuse across rebuilds in tree.pl must not change a tree)
    rng = np.random.default_rng(11)
    steps = walk(rng, 5, 4, 100)
    fresh(prolog, [])
    learn(prolog, search)
    full = MODEL + "_full"
    rebuilt = 0
    for p, a, n in steps:
        r = prolog.query_once(_Q_UPDATE_VS_FULL,
                              {"M": MODEL, "F": full, "P": p, "A": a, "N": n, "S": search})
        assert r["Bad"] == [], (p, a, n)
        rebuilt += len(r["R"])
    assert rebuilt > 100
    prolog.query_once("experience:clear_experience(F), tree:clear_model(F)", {"F": full})


def test_stats_and_options_reach_python(prolog):
    fresh(prolog, walk(np.random.default_rng(1), 5, 1, 100))
    stats = learn(prolog, "shallowest", max_depth=2)
    for key in ("nodes", "cache_hits", "failed", "exhausted", "trees", "seconds", "rebuilt"):
        assert key in stats
    assert stats["op"] == "learn" and stats["cells"] == 25
    opts = prolog.query_once("findall([_K, _V], tree:model_option(M, _K, _V), Out)",
                             {"M": MODEL})["Out"]
    assert ["search", "shallowest"] in opts and ["max_depth", 2] in opts


_Q_SET_OPTIONS = "tree:set_model_options(M, [max_depth(D), search(S), shape(5, 5)])"


def test_set_model_options_are_what_updates_rebuild_with(prolog):
    rng = np.random.default_rng(4)
    fresh(prolog, walk(rng, 5, 2, 200))
    learn(prolog, "shallowest")
    prolog.query_once(_Q_SET_OPTIONS, {"M": MODEL, "D": 0, "S": "paper"})
    opts = prolog.query_once("findall([_K, _V], tree:model_option(M, _K, _V), Out)",
                             {"M": MODEL})["Out"]
    assert ["search", "paper"] in opts and ["max_depth", 0] in opts
    assert not any(k == "shape" for k, _ in opts)      # accepted, not stored
    rebuilt_failed = []
    for p, a, n in walk(rng, 5, 1, 100):
        r = prolog.query_once("tree:update_model(M, P, A, N, R)",
                              {"M": MODEL, "P": p, "A": a, "N": n})["R"]
        if r:
            stats = prolog.query_once("tree:model_stats(M, D)", {"M": MODEL})["D"]
            rebuilt_failed = [c for c in r if c in stats["failed"]]
            break
    # depth 0 allows only leaves: a rebuilt cell whose instances disagree has no tree
    assert rebuilt_failed


def test_set_model_options_rejects_a_bad_order(prolog):
    with pytest.raises(PrologError):
        prolog.query_once(_Q_SET_OPTIONS, {"M": MODEL, "D": 3, "S": "deepest"})


# -- knowing what it does not know (shallowest abstains without support) --------------------
_Q_LEARN_ABSTAIN = "tree:learn_model(M, [search(shallowest), abstain(B)])"


def wrong_unknown(pred, truth):
    cells = [(a, b) for p, t in zip(pred, truth) for a, b in zip(p, t)]
    wrong = sum(a != b and a != "unknown" for a, b in cells)
    unknown = sum(a == "unknown" for a, _ in cells)
    return wrong / len(cells), unknown / len(cells)


@pytest.mark.parametrize("seed", [34, 35, 69])
def test_shallowest_makes_no_confident_mistake_where_the_frame_rule_alone_did(prolog, seed):
    # seeds where the frame rule alone predicts wrong labels in unseen layouts: 34 never
    # tried `left` into rock (a value its splits never saw), 35 and 69 have leaves whose few
    # instances support two readings (a class and a copy, two copies)
    rng = np.random.default_rng(seed)
    fresh(prolog, walk(rng, 5, 4, 600))
    queries, truth = every_transition(rng, 5, 5)
    prolog.query_once(_Q_LEARN_ABSTAIN, {"M": MODEL, "B": "false"})
    before, _ = wrong_unknown(predict(prolog, queries), truth)
    prolog.query_once(_Q_LEARN_ABSTAIN, {"M": MODEL, "B": "true"})
    wrong, unknown = wrong_unknown(predict(prolog, queries), truth)
    assert before > 0.001
    assert wrong == 0 and unknown <= 0.02
    assert prolog.query_once("tree:model_consistent(M, V)", {"M": MODEL})["V"] == []


def test_shallowest_trees_have_no_other_branch_and_unseen_values_are_unknown(prolog):
    # a split lists the values its instances showed; a value never seen anywhere has no
    # alike labels, so no branch: unknown (cells that keep their label still predict)
    rng = np.random.default_rng(3)
    fresh(prolog, walk(rng, 5, 4, 600))
    learn(prolog, "shallowest")
    trees = prolog.query_once("( tree:model_tree(M, _, _T), sub_term(split(_, _, _O), _T), "
                              "_O \\== none -> Other = true ; Other = false )", {"M": MODEL})
    assert trees["Other"] == "false"
    p, a, _ = walk(np.random.default_rng(4), 5, 1, 1)[0]
    p[12 + 1] = "lava"                  # right of the agent: a label no instance showed
    n = predict(prolog, [[p, "right"]])[0]
    assert n.count("unknown") >= 20     # every cell that would shift left


# The carrying attribute's law under `pickup` (cell 82) as a model that picked up red and
# green keys learns it, and the cell in front (32), where a blue key was only walked into
# (it blocks, as a wall does): Alike(key_blue) = {key_red, wall}, which go different ways
# in cell 82's split, so the evidence gives key_blue no branch there.
_PICKUP_TREES = (
    "[82-split(cell(32), [empty-leaf(copy(82)), {g}-leaf(copy(32)), {r}-leaf(copy(32)),"
    " wall-leaf(copy(82))], none),"
    " 32-split(cell(32), [empty-leaf(class(floor)), {b}-leaf(copy(32)), {r}-leaf(copy(32)),"
    " wall-leaf(copy(32))], none)]")
_Q_FILL = ("tree_alike:alike_fill({trees}, _F), memberchk(82-_T, _F), "
           "( _T = split(_, _Bs, _), memberchk({b}-_S, _Bs) -> format(string(S), '~q', [_S]) "
           "; S = none )")


def _filled_for(prolog, r, g, b):
    trees = _PICKUP_TREES.format(r=r, g=g, b=b)
    return prolog.query_once(_Q_FILL.format(trees=trees, b=b))["S"]


def test_alike_fill_gives_an_unseen_colour_the_branch_of_its_colour_siblings(prolog):
    # key_blue never picked up: its colour siblings key_red and key_green both take the
    # label in front, so key_blue does too (a mission learned for some colours carries)
    assert _filled_for(prolog, "key_red", "key_green", "key_blue") == "leaf(copy(32))"


def _door_blue_branch(prolog, trees):
    """Cell 32's branch for door_blue_locked after the alike fill of ``trees``."""
    return prolog.query_once(
        "tree_alike:alike_fill(" + trees + ", _F), memberchk(32-split(_, _Bs, _), _F), "
        "memberchk(door_blue_locked-_S, _Bs), format(string(S), '~q', [_S])")["S"]


def test_alike_fill_reads_a_siblings_subtree_in_the_unseen_colour(prolog):
    # the law as the search finds it names each colour (class(key_red), class(key_green)):
    # read in blue, both are class(key_blue), so they agree and key_blue gets that
    trees = _PICKUP_TREES.format(r="key_red", g="key_green", b="key_blue").replace(
        "key_green-leaf(copy(32))", "key_green-leaf(class(key_green))").replace(
        "key_red-leaf(copy(32))", "key_red-leaf(class(key_red))", 1)
    assert prolog.query_once(_Q_FILL.format(trees=trees, b="key_blue"))["S"] == \
        "leaf(class(key_blue))"
    # a toggle law on a locked door that opens with the key of its colour: read for blue
    toggle = ("[32-split(cell(32), [door_red_locked-split(cell(82), [key_red-leaf("
              "class(door_red_open)), nothing-leaf(copy(32))], none), wall-leaf(copy(32))],"
              " none), 33-split(cell(32), [door_blue_locked-leaf(copy(33)),"
              " wall-leaf(class(x))], none)]")
    assert _door_blue_branch(prolog, toggle) == (
        "split(cell(82),[key_blue-leaf(class(door_blue_open)),nothing-leaf(copy(32))],none)")


def test_alike_fill_swaps_the_two_colours_in_a_siblings_subtree(prolog):
    # the red door's toggle law names both keys (the blue one leaves it locked): read for
    # the blue door the two keys trade places; a one-way recolouring made two branches
    # of key_blue (a tree no later fill or update could read)
    toggle = ("[32-split(cell(32), [door_red_locked-split(cell(82), [key_blue-leaf("
              "copy(32)), key_red-leaf(class(door_red_open)), nothing-leaf(copy(32))],"
              " none), wall-leaf(copy(32))], none), 33-split(cell(32),"
              " [door_blue_locked-leaf(copy(33)), wall-leaf(class(x))], none)]")
    assert _door_blue_branch(prolog, toggle) == (
        "split(cell(82),[key_blue-leaf(class(door_blue_open)),key_red-leaf(copy(32)),"
        "nothing-leaf(copy(32))],none)")


def test_a_model_read_from_a_file_keeps_its_trees_through_a_rebuild(prolog):
    # a model given its trees whole (a model file read) and then updated: the alike fill
    # reads every tree, not only those rebuilt, so no other cell loses its tree
    rng = np.random.default_rng(5)
    data = walk(rng, 5, 4, 400)
    fresh(prolog, data)
    learn(prolog, "shallowest")
    trees = prolog.query_once("findall(_C-_T, tree:model_tree(M, _C, _T), _Ts), "
                              "tree:set_model_trees(M, _Ts), "
                              "tree:set_model_options(M, [search(shallowest), max_depth(3)]), "
                              "aggregate_all(count, tree:model_tree(M, _, _), N)", {"M": MODEL})["N"]
    p, a, q = walk(np.random.default_rng(6), 5, 1, 1)[0]
    q = list(q)
    q[0] = "lava" if q[0] != "lava" else "rock"          # a transition no tree predicts
    prolog.query_once("tree:update_model(M, P, A, N, _)", {"M": MODEL, "P": p, "A": a, "N": q})
    after = prolog.query_once("aggregate_all(count, tree:model_tree(M, _, _), N)",
                              {"M": MODEL})["N"]
    assert trees >= 20 and after >= trees - 1


def test_alike_fill_colour_rule_needs_the_same_type_and_state(prolog):
    # labels without colour features (the paper's kind) have no siblings: no branch
    assert _filled_for(prolog, "keyred", "keygreen", "keyblue") == "none"
    # another type, or the same type in another state, is no sibling
    assert _filled_for(prolog, "ball_red", "ball_green", "key_blue") == "none"
    assert _filled_for(prolog, "door_red_closed", "door_green_closed",
                       "door_blue_locked") == "none"
    assert _filled_for(prolog, "door_red_closed", "door_green_closed",
                       "door_blue_closed") == "leaf(copy(32))"


def test_alike_fill_colour_rule_needs_the_siblings_to_agree(prolog):
    trees = ("[82-split(cell(32), [key_green-leaf(copy(82)), key_red-leaf(copy(32))], none),"
             " 32-split(cell(32), [key_blue-leaf(copy(32)), key_red-leaf(copy(32)),"
             " wall-leaf(class(x))], none)]")
    # Alike(key_blue) = {key_red}: the evidence decides (copy(32)) before the colour rule
    assert prolog.query_once(_Q_FILL.format(trees=trees, b="key_blue"))["S"] == "leaf(copy(32))"
    disagree = ("[82-split(cell(32), [key_green-leaf(copy(82)), key_red-leaf(copy(32))], none),"
                " 32-split(cell(32), [key_blue-leaf(class(x)), key_red-leaf(copy(32)),"
                " wall-leaf(class(x))], none)]")
    # Alike(key_blue) = {wall}, not in cell 82's split; key_red and key_green disagree there
    assert prolog.query_once(_Q_FILL.format(trees=disagree, b="key_blue"))["S"] == "none"


def test_alike_fill_colour_rule_takes_what_most_siblings_read(prolog):
    # Fetch-5x5-N2 seed 7302: the pick-up law for `carrying` had key_green and key_grey
    # take the label in front and key_purple an odd proxy subtree (a test of cell 30);
    # key_blue, never picked up, stayed unknown, so no plan could reach a blue key's
    # pick-up and the agent walked at random to the episode's end. Two of three siblings
    # agree: key_blue gets theirs; one against one (no majority) leaves it unknown.
    three = ("[82-split(cell(32), [key_green-leaf(copy(32)), key_grey-leaf(copy(32)),"
             " key_purple-split(cell(30), [key_purple-leaf(copy(30))], none),"
             " wall-leaf(copy(82))], none),"
             " 32-split(cell(32), [key_blue-leaf(copy(32)), wall-leaf(class(x))], none)]")
    assert prolog.query_once(_Q_FILL.format(trees=three, b="key_blue"))["S"] == "leaf(copy(32))"
    two = three.replace(" key_grey-leaf(copy(32)),", "")
    assert prolog.query_once(_Q_FILL.format(trees=two, b="key_blue"))["S"] == "none"


def test_action_fallback_reaches_the_learner_and_keeps_the_other_actions(prolog):
    """``WorldModel(action_fallback=True)``: the option crosses the bridge (janus's True),
    and a cell whose ``up`` outcome needs two tests where ``max_depth`` allows one after
    the action (cell 1 after ``up``: ``a`` iff cells 2 and 3 agree; after ``down``: cell
    3's label) keeps its ``down`` tree, listed ``partial``; without the option the cell
    has no tree and predicts nothing for either action."""
    from lead1.model.vocabulary import Vocabulary
    from lead1.model.world_model import WorldModel

    vocab = Vocabulary(shape=(1, 3), actions=("up", "down"), labels=("a", "b"))
    triples = []
    for x1 in "ab":
        for x2 in "ab":
            for x3 in "ab":
                triples.append(([x1, x2, x3], "up", ["a" if x2 == x3 else "b", x2, x3]))
                triples.append(([x1, x2, x3], "down", [x3, x2, x3]))
    predictions = {}
    for fallback in (True, False):
        m = WorldModel("fallback_py", vocab, max_depth=2, search="shallowest",
                       action_fallback=fallback)
        assert ("action_fallback" in m.options()) == fallback
        for p, a, n in triples:
            m.add(p, a, n)
        m.learn()
        learner = m.stats()["learner"]
        assert learner["partial"] == ([1] if fallback else [])
        assert learner["failed"] == ([] if fallback else [1])
        predictions[fallback] = (m.predict(["a", "a", "b"], "down"),
                                 m.predict(["a", "a", "b"], "up"))
        m.clear()
    assert predictions[True] == (["b", "a", "b"], [None, "a", "b"])
    assert predictions[False] == ([None, "a", "b"], [None, "a", "b"])


# The order `colour_first` (tree_alike.pl): UnlockPickup's kind of model. A yellow closed
# door walked into blocks as the grey locked door does (cell 1's split), so Alike of it is
# {door_grey_locked}; under `toggle` (cell 32) the grey closed door opens and the locked
# one stays.
_TOGGLE_TREES = (
    "[1-split(cell(32), [door_grey_locked-leaf(copy(1)), door_yellow_closed-leaf(copy(1)),"
    " empty-leaf(class(x))], none),"
    " 32-split(cell(32), [door_grey_closed-leaf(class(door_grey_open)),"
    " door_grey_locked-leaf(copy(32))], none)]")


def _filled_in(prolog, trees, order, cell, path, value):
    """The branch ``value`` gets in ``cell``'s tree filled in ``order``, at the split that
    ``path`` (branch values from the root) leads to; "none" where it gets none."""
    return prolog.query_once(
        "tree_alike:alike_fill(" + trees + ", O, _F), memberchk(C-_T0, _F), "
        "foldl([_V, split(_, _Bs0, _), _S0]>>memberchk(_V-_S0, _Bs0), Path, _T0, _T), "
        "( _T = split(_, _Bs, _), memberchk(Value-_S, _Bs) -> format(string(S), '~q', [_S]) "
        "; S = none )",
        {"O": order, "C": cell, "Path": path, "Value": value})["S"]


def test_colour_first_gives_an_unseen_colour_its_siblings_law_before_the_alike_labels(prolog):
    # alike_first (the default): the evidence of one blocked walk decides, the yellow
    # closed door stays under toggle; colour_first: its sibling, the grey closed door,
    # read in yellow, opens
    assert _filled_in(prolog, _TOGGLE_TREES, "alike_first", 32, [],
                      "door_yellow_closed") == "leaf(copy(32))"
    assert _filled_in(prolog, _TOGGLE_TREES, "colour_first", 32, [],
                      "door_yellow_closed") == "leaf(class(door_yellow_open))"
    # where no sibling is listed, colour_first falls back on Alike
    no_sibling = _TOGGLE_TREES.replace("door_grey_closed-leaf(class(door_grey_open)),", "")
    assert _filled_in(prolog, no_sibling, "colour_first", 32, [],
                      "door_yellow_closed") == "leaf(copy(32))"


def test_colour_first_reads_a_sibling_where_the_colour_swap_puts_it(prolog):
    # under "carrying key_grey" (cell 82) the grey locked door opens: swapped with yellow
    # that law is "key_yellow opens the yellow door", another branch, so it is no
    # evidence for the yellow door under key_grey, which gets nothing there (alike_first
    # reads the grey door's branch in yellow as it stands: the yellow door opens)
    trees = ("[1-split(cell(32), [door_yellow_locked-leaf(copy(1)), wall-leaf(class(x))], none),"
             " 32-split(cell(82), [key_grey-split(cell(32), [door_grey_locked-leaf("
             "class(door_grey_open)), wall-leaf(copy(32))], none),"
             " nothing-leaf(copy(32))], none)]")
    assert _filled_in(prolog, trees, "alike_first", 32, ["key_grey"],
                      "door_yellow_locked") == "leaf(class(door_yellow_open))"
    assert _filled_in(prolog, trees, "colour_first", 32, ["key_grey"],
                      "door_yellow_locked") == "none"
    # a sibling of a third colour, whose swap leaves the way as it is, counts there
    red = trees.replace("wall-leaf(copy(32))], none),", "door_red_locked-leaf(copy(32)), "
                        "wall-leaf(copy(32))], none),")
    assert _filled_in(prolog, red, "colour_first", 32, ["key_grey"],
                      "door_yellow_locked") == "leaf(copy(32))"
    # and the grey door's law is the yellow door's under key_yellow, the swapped way
    yellow = trees.replace("nothing-leaf(copy(32))", "key_yellow-split(cell(32), "
                           "[wall-leaf(copy(32))], none), nothing-leaf(copy(32))")
    assert _filled_in(prolog, yellow, "colour_first", 32, ["key_yellow"],
                      "door_yellow_locked") == "leaf(class(door_yellow_open))"
    assert _filled_in(prolog, yellow, "alike_first", 32, ["key_yellow"],
                      "door_yellow_locked") == "none"


def test_colour_first_searched_laws_and_own_first_cross_the_bridge_and_are_kept(prolog):
    from lead1.model.vocabulary import Vocabulary
    from lead1.model.world_model import WorldModel

    vocab = Vocabulary(shape=(1, 2), actions=("up", "down"), labels=("a", "b"))
    for option in ("colour_first", "searched_laws", "own_first"):
        for on in (True, False):
            m = WorldModel("colour_py", vocab, max_depth=2, search="shallowest",
                           **{option: on})
            assert (option in m.options()) == on
            m.add(["a", "b"], "up", ["b", "b"])
            m.learn()
            kept = prolog.query_once("tree:model_option(M, K, V)",
                                     {"M": "colour_py", "K": option})["V"]
            assert kept == ("true" if on else "false")
            m.clear()


def test_searched_laws_reads_a_sampled_cells_law_without_the_fills_branches(prolog):
    # search `relative` states the laws it reads from the sampled cells (law_source/4):
    # by default their trees as the alike fill completed them (value b filled), with
    # searched_laws their trees as searched, guards as tests and no filled branch
    r = prolog.query_once(
        "retractall(tree:raw_tree(lt_src, _, _)), retractall(tree:model_tree(lt_src, _, _)), "
        "assertz(tree:raw_tree(lt_src, 1, split(cell(2), [a-guard(copy(1), "
        "split(cell(3), [x-leaf(copy(1))], none))], none))), "
        "assertz(tree:model_tree(lt_src, 1, split(cell(2), [a-leaf(copy(1)), "
        "b-leaf(copy(1))], none))), "
        "tree:law_source(lt_src, _{searched_laws: true}, 1, _T1), "
        "tree:law_source(lt_src, _{searched_laws: false}, 1, _T2), "
        "retractall(tree:raw_tree(lt_src, _, _)), retractall(tree:model_tree(lt_src, _, _)), "
        "format(string(S1), '~q', [_T1]), format(string(S2), '~q', [_T2])", {})
    assert r["S1"] == "split(cell(2),[a-split(cell(3),[x-leaf(copy(1))],none)],none)"
    assert r["S2"] == "split(cell(2),[a-leaf(copy(1)),b-leaf(copy(1))],none)"


def _putnear_drops():
    """PutNear's drops in a 3 x 3 view (the cell in front is cell 2, `carrying` cell 10):
    a ball dropped on an empty cell, a key into a wall and on an empty cell, and drops
    with nothing carried."""
    def step(carry, ahead, ahead_after, carry_after):
        p = ["empty"] * 9 + [carry]
        n = ["empty"] * 9 + [carry_after]
        p[1], n[1] = ahead, ahead_after
        return p, "drop", n
    return [step("ball", "empty", "ball", "nothing"), step("key", "wall", "wall", "key"),
            step("key", "empty", "key", "nothing"), step("nothing", "empty", "empty", "nothing"),
            step("nothing", "wall", "wall", "nothing")]


def test_own_first_tests_the_cell_itself_before_what_is_carried(prolog):
    """Search relative ranks the agent's attributes before any grid cell, so the cell in
    front's `drop` law splits on `carrying` first, and a ball, seen dropped only on an
    empty cell, is predicted to go into a wall too. With own_first the split is on the
    cell itself (a wall keeps its label), as deep, and the drop into the wall is right."""
    from lead1.model.vocabulary import Vocabulary
    from lead1.model.world_model import WorldModel

    vocab = Vocabulary((3, 3), ("drop", "noop"), ("empty", "wall", "ball", "key", "nothing"),
                       ("carrying",))
    ball_at_wall = ["empty"] * 9 + ["ball"]
    ball_at_wall[1] = "wall"
    ahead = {}
    for on in (False, True):
        m = WorldModel("own_first_py", vocab, max_depth=3, search="relative", own_first=on)
        for p, a, n in _putnear_drops():
            m.add(p, a, n)
        m.learn()
        ahead[on] = m.predict(ball_at_wall, "drop")[1]
        # every stored drop is still predicted as it happened
        assert all(m.predict(p, a) == n for p, a, n in _putnear_drops())
        m.clear()
    assert ahead == {False: "ball", True: "wall"}
