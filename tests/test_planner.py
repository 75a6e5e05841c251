"""The planner on learned models: compiled prediction and shortest plans in true worlds."""
from __future__ import annotations

import numpy as np
import pytest

from lead1.model.world_model import WorldModel
from lead1.model.planner import plan
from lead1.envs.walks import random_walks
from lead1.envs.world import World, random_layout


def compiled_predict(prolog, model, p, a):
    return prolog.query_once("plan:compiled_predict(M, P, A, N)",
                             {"M": model.name, "P": list(p), "A": a})["N"]


@pytest.mark.parametrize("search", ["paper", "shallowest"])
def test_compiled_prediction_equals_tree_prediction(prolog, search):
    model = WorldModel(f"plan_cmp_{search}", (5, 5), search=search)
    for t in random_walks(np.random.default_rng(1), (5, 5), 360, 3):
        model.add(*t)
    model.learn()
    probe = random_walks(np.random.default_rng(9), (5, 5), 180, 3)
    for p, a, _ in probe:
        trees = prolog.query_once("tree:predict_percept(M, P, A, N)",
                                  {"M": model.name, "P": list(p), "A": a})["N"]
        compiled = prolog.query_once("plan:compiled_predict(M, P, A, N)",
                                     {"M": model.name, "P": list(p), "A": a})["N"]
        assert compiled == trees
    # a rebuilt tree is recompiled: a transition the trees mispredict (a percept never
    # stored, its next percept the prediction with cell 1 changed) makes update rebuild
    # cell 1's tree; the compiled clause must change with it
    stored = {(tuple(q), b) for q, b, _ in model.experience()}
    p, a, _ = next(t for t in probe if (tuple(t[0]), t[1]) not in stored)
    predicted = compiled_predict(prolog, model, p, a)
    surprise = list(predicted)
    surprise[0] = "flower" if predicted[0] != "flower" else "sand"
    surprise = [lab if lab != "unknown" else "ground" for lab in surprise]
    hash_before = prolog.query_once("plan:compiled_generation(M, H)", {"M": model.name})["H"]
    rebuilt = model.update(p, a, surprise)
    assert 0 in rebuilt
    after = compiled_predict(prolog, model, p, a)
    assert prolog.query_once("plan:compiled_generation(M, H)", {"M": model.name})["H"] != hash_before
    assert after == prolog.query_once("tree:predict_percept(M, P, A, N)",
                                      {"M": model.name, "P": list(p), "A": a})["N"]
    assert after[0] in (surprise[0], "unknown") and after[0] != predicted[0]
    model.clear()


def test_plans_are_shortest_in_unseen_worlds(prolog):
    """With a right model (shallowest, 1500 walks), BFS plans are the true shortest paths."""
    model = WorldModel("plan_opt", (5, 5), search="shallowest")
    for t in random_walks(np.random.default_rng(2), (5, 5), 1500, 4):
        model.add(*t)
    model.learn()
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(10):
        w = World(random_layout(rng, (5, 5), 0.3))
        cells = w.passable_cells()
        start, goal = (cells[int(i)] for i in rng.choice(len(cells), 2, replace=False))
        best = w.shortest_path_length(start, {goal})
        if best is None or w.percept(start) == w.percept(goal):
            continue
        r = plan(model.name, w.percept(start), w.percept(goal))
        assert r["status"] == "found"
        assert len(r["actions"]) == best
        pos = start
        for a in r["actions"]:
            pos = w.step(pos, a)
        assert w.percept(pos) == w.percept(goal)
        checked += 1
    assert checked >= 5
    model.clear()


def test_distance_heuristic_finds_plans_as_short_in_no_more_nodes(prolog):
    """plan_heuristic=distance (best-first from the learned goal test, next to a tree):
    every plan as long as breadth-first's (the true shortest: the bound is admissible
    and consistent in these worlds), in no more nodes over all."""
    from lead1.model.goal_test import GoalTest

    model = WorldModel("plan_heur", (5, 5), search="shallowest")
    for t in random_walks(np.random.default_rng(2), (5, 5), 1500, 4):
        model.add(*t)
    model.learn()
    goal = GoalTest(model.name, (5, 5))
    rng = np.random.default_rng(11)
    worlds = [World(random_layout(rng, (5, 5), 0.3)) for _ in range(8)]
    for w in worlds[:4]:
        for pos in w.passable_cells():
            goal.observe(w.percept(pos), int(w.next_to(pos, "tree")))
    assert goal.rule() == "goal(P) :- near(P, tree, 1)."
    nodes = {"none": 0, "distance": 0}
    checked = 0
    for w in worlds[4:]:
        targets = set(w.goal_states("tree"))
        for start in w.passable_cells():
            best = w.shortest_path_length(start, targets)
            if not best:
                continue
            for h in nodes:
                r = plan(model.name, w.percept(start), heuristic=h, node_cap=100000)
                assert r["status"] == "found" and len(r["actions"]) == best, (h, r)
                nodes[h] += r["nodes"]
            checked += 1
    assert checked >= 10
    assert nodes["distance"] <= nodes["none"], nodes
    model.clear()
    goal.clear()


def test_goal_test_on_states_equals_goal_holds(prolog):
    """The planner tests its states (percept compounds) with goal.pl's own compiled checks,
    without goal_holds/2's list and validation: the two agree on every percept."""
    from lead1.model.goal_test import GoalTest

    rng = np.random.default_rng(5)
    worlds = [World(random_layout(rng, (5, 5), 0.3)) for _ in range(6)]
    goal = GoalTest("plan_states_goal", (5, 5))
    for w in worlds[:3]:
        for pos in w.passable_cells():
            goal.observe(w.percept(pos), int(w.next_to(pos, "tree")))
    assert goal.rule() is not None
    holds = {True: 0, False: 0}
    for w in worlds[3:]:
        for pos in w.passable_cells():
            p = list(w.percept(pos))
            mine = prolog.query_bool(
                "goal:goal_state_test(M, _T), _S =.. [p|P], goal:state_test_holds(_T, _S)",
                {"M": goal.model, "P": p})
            theirs = prolog.query_bool("goal:goal_holds(M, P)", {"M": goal.model, "P": p})
            assert mine == theirs, p
            holds[mine] += 1
    assert holds[True] and holds[False]          # both answers were checked
    goal.clear()
