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


@pytest.fixture(scope="module")
def doorkey_agent(prolog):
    """An agent of MiniGrid DoorKey-5x5 after 8 episodes with the MiniGrid defaults (its
    view egocentric: 9 x 9 cells and the carried object), kept for the view tests."""
    from lead1.runs.trial import make_agent, run_trial

    env = "MiniGrid-DoorKey-5x5-v0"
    agent = make_agent("lead1", None, 3, {}, env_id=env)
    run_trial(None, "lead1", 0, 3, 8, agent=agent, env_id=env)
    yield agent
    agent.close()


def test_view_states_predict_what_the_trees_predict(prolog, doorkey_agent):
    """plan_states=view: a state is a pose over the start percept and the cells that
    differ (prolog/plan_view.pl); read back whole along random paths of ten actions, it
    equals the compiled clause's percept, step after step, and the trees' own
    (tree:predict_percept/4) on the first step: turns, steps into view, blocked moves."""
    name = doorkey_agent._name
    starts = [list(p) for p, _, _ in doorkey_agent.model.experience()]
    actions = prolog.query_once("vocabulary:model_actions(M, As)", {"M": name})["As"]
    rng = np.random.default_rng(0)
    poses = set()
    for _ in range(40):
        p = starts[int(rng.integers(len(starts)))]
        path = [actions[int(rng.integers(len(actions)))] for _ in range(10)]
        view = prolog.query_once("plan:view_path(M, P, As, Ps)",
                                 {"M": name, "P": p, "As": path})["Ps"]
        trees = prolog.query_once("tree:predict_percept(M, P, A, N)",
                                  {"M": name, "P": p, "A": path[0]})["N"]
        assert list(view[0]) == list(trees)
        for a, v in zip(path, view):
            p = compiled_predict(prolog, doorkey_agent.model, p, a)
            assert list(v) == list(p), (a, path)
        poses.add(tuple(path))
    assert len(poses) == 40


def test_view_states_plan_as_whole_states_do(prolog, doorkey_agent):
    """The same plans from view states as from whole percepts (the learned goal test
    best-first, the local exploration goal breadth-first), from the agent's percepts."""
    from lead1.model.planner import plan

    name = doorkey_agent._name
    starts = [list(p) for p, _, _ in doorkey_agent.model.experience()][::7]
    cells = doorkey_agent._local_cells
    found = 0
    for p in starts:
        for kw in ({"heuristic": "distance", "unknown": "keep"},
                   {"explore": "local", "local": (cells, [])}):
            whole = plan(name, p, node_cap=3000, states="whole", **kw)
            view = plan(name, p, node_cap=3000, states="view", **kw)
            assert (view["status"], view["actions"]) == (whole["status"], whole["actions"])
            found += whole["status"] == "found"
    assert found >= 10


def test_plan_states_is_a_checked_parameter():
    from lead1.agents.lead1 import Lead1Config
    from lead1.errors import InputError

    assert Lead1Config().plan_states == "whole"
    assert Lead1Config.from_params({"plan_states": "view"}).plan_states == "view"
    with pytest.raises(InputError, match="'plan_states'"):
        Lead1Config.from_params({"plan_states": "lazy"})


def _synthetic_laws(h):
    """Laws of an h x h egocentric view as plan_view:view_law/5 takes them, and the same
    laws on whole percepts: forward (every cell takes the label of the cell ahead, the
    front row becomes outside), back (the cell behind, the back row outside), turn (a
    quarter turn of the view); one group of leaves each."""
    c = h // 2

    def cell(y, x):
        return (y + c) * h + (x + c) + 1 if abs(y) <= c and abs(x) <= c else None

    moves = {"forward": lambda y, x: cell(y - 1, x), "back": lambda y, x: cell(y + 1, x),
             "turn": lambda y, x: cell(x, -y)}
    law = {}
    for a, src in moves.items():
        law[a] = [(cell(y, x), src(y, x)) for y in range(-c, c + 1) for x in range(-c, c + 1)]
    text = {a: "[leaf(0)-[" + ",".join(f"{i}-[{'copy(%d)' % j if j else 'class(outside)'}]"
                                       for i, j in pairs) + "]]"
            for a, pairs in law.items()}
    return law, text


def test_view_states_write_what_a_step_brings_into_the_start_view(prolog):
    """A row a step brings into view is `outside` by the law; where the pose shows it
    inside the start view (after steps back), the start's labels there are overridden:
    the view states along forward, back and turn paths equal the laws applied to whole
    percepts."""
    h = 5
    law, text = _synthetic_laws(h)
    laws = "[" + ",".join(f"{a}-_L{a}" for a in law) + "]"
    goals = ", ".join(f"plan_view:view_law({h}, {h}, {h * h}, {t}, _L{a})"
                      for a, t in text.items())
    start = [f"l{i}" for i in range(1, h * h + 1)]          # no `outside` in the start
    rng = np.random.default_rng(4)
    for _ in range(30):
        path = [str(a) for a in rng.choice(["forward", "back", "back", "turn"], 12)]
        got = prolog.query_once(
            f"{goals}, plan_view:view_context({h}, {h}, P, {laws}, _C), "
            "plan_view:view_start(_C, _S0), plan_view:view_walk(_C, _S0, As, Vs)",
            {"P": start, "As": path})["Vs"]
        p = list(start)
        for a, v in zip(path, got):
            p = [p[j - 1] if j else "outside" for _, j in law[a]]
            assert list(v) == p, path


def test_distance_bound_reads_a_mission_relation(prolog):
    """A mission model's goal `obj_at(P, 1, -1, 0)` (the mission's object in front of the
    agent) bounds the actions left as the grid's `at` literal does, by the nearest cell
    holding that object: BabyAI-GoToRedBall seed 7304, episode 28, with seven other
    objects in the room, ran breadth-first into the node cap (2,250) without it and
    explored instead of going to the red ball."""
    from lead1.envs.missions import MISSION_ATTRIBUTES
    from lead1.model.goal_test import GoalTest
    from lead1.model.vocabulary import Vocabulary

    attrs = MISSION_ATTRIBUTES + ("last_action",)
    v = Vocabulary((7, 7), ("forward", "done"),
                   ("empty", "wall", "none", "go_to", "ball", "key", "red", "blue",
                    "ball_red", "ball_blue", "key_red", "forward", "done"), attrs)
    gt = GoalTest("mission_bound", v)

    def percept(cells, colour="red"):
        grid = ["empty"] * 49
        for i, label in cells.items():
            grid[i] = label
        return grid + ["go_to", colour, "ball", "none", "none", "none", "forward"]

    try:
        front, left, behind = 17, 23, 31      # agent at cell 24: (-1, 0), (0, -1), (1, 0)
        for c, other in (("red", "blue"), ("blue", "red")):
            gt.observe(percept({front: f"ball_{c}"}, c), 1)
            gt.observe(percept({left: f"ball_{c}"}, c), 0)
            gt.observe(percept({behind: f"ball_{c}"}, c), 0)
            gt.observe(percept({front: f"ball_{other}", 0: f"ball_{c}"}, c), 0)
        assert gt.rule() == "goal(P) :- obj_at(P, 1, -1, 0)."

        def bound(cells):
            return prolog.query_once(
                "plan:distance_spec(M, whole, _S0), _T =.. [p|P],"
                "plan:resolve_objects(_S0, M, _T, _S), plan:h_value(_S, _T, H)",
                {"M": gt.model, "P": percept(cells)})["H"]

        # the red ball 6 steps away (cell 48: three rows down, three columns right):
        assert bound({48: "ball_red"}) == 6 - 1
        # the blue ball and the red key are not the mission's object: only the red ball counts
        assert bound({48: "ball_red", 16: "ball_blue", 18: "key_red"}) == 5
        assert bound({front: "ball_red"}) == 0
        assert bound({}) == 0                  # no such object in view: no bound
    finally:
        gt.clear()


def test_distance_bound_reads_a_carried_mission_object(prolog):
    """A mission model's goal `obj_in(P, 1, carrying)` (pick up the mission's object)
    bounds the actions left by the nearest cell holding that object (one step less
    brings it ahead, the pick-up takes it), and by nothing once it is carried:
    KeyCorridor's and Fetch's goal searches were breadth-first without it."""
    from lead1.envs.missions import MISSION_ATTRIBUTES
    from lead1.model.goal_test import GoalTest
    from lead1.model.vocabulary import Vocabulary

    attrs = ("carrying",) + MISSION_ATTRIBUTES + ("last_action",)
    v = Vocabulary((7, 7), ("forward", "pickup"),
                   ("empty", "wall", "none", "nothing", "pick_up", "ball", "key", "red",
                    "blue", "ball_red", "ball_blue", "key_red", "forward", "pickup"), attrs)
    gt = GoalTest("carried_bound", v)

    def percept(cells, carrying="nothing", colour="red"):
        grid = ["empty"] * 49
        for i, label in cells.items():
            grid[i] = label
        return grid + [carrying, "pick_up", colour, "ball", "none", "none", "none", "pickup"]

    try:
        front = 17                            # agent at cell 24, (-1, 0) ahead
        for c, other in (("red", "blue"), ("blue", "red")):
            gt.observe(percept({}, f"ball_{c}", c), 1)
            gt.observe(percept({front: f"ball_{c}"}, "nothing", c), 0)
            gt.observe(percept({}, f"ball_{other}", c), 0)
        assert gt.rule() == "goal(P) :- obj_in(P, 1, carrying)."

        def bound(cells, carrying="nothing"):
            # as the planner reads it: the object's labels resolved under the mission
            return prolog.query_once(
                "plan:distance_spec(M, whole, _S0), _T =.. [p|P],"
                "plan:resolve_objects(_S0, M, _T, _S), plan:h_value(_S, _T, H)",
                {"M": gt.model, "P": percept(cells, carrying)})["H"]

        assert bound({48: "ball_red"}) == 6    # three rows down, three columns right
        assert bound({48: "ball_red", 16: "ball_blue", 18: "key_red"}) == 6
        assert bound({front: "ball_red"}) == 1
        assert bound({48: "ball_red"}, carrying="ball_red") == 0
        assert bound({48: "ball_red"}, carrying="key_red") == 6
        assert bound({}) == 0                  # no such object in view: no bound
    finally:
        gt.clear()


def test_distance_search_ends_at_once_where_the_goal_label_cannot_appear(prolog):
    """A goal test that needs a label no cell of the start holds and no leaf of the
    model predicts (copy leaves only move labels): the search is `none` and exhausted
    without expanding a node, where breadth-first searches the whole reachable space
    (an egocentric map before its goal was seen); with the label in view, the same plan
    as breadth-first's."""
    from lead1.model.goal_test import GoalTest

    model = WorldModel("plan_absent", (5, 5), search="shallowest")
    for t in random_walks(np.random.default_rng(2), (5, 5), 1500, 4):
        model.add(*t)
    model.learn()
    made = prolog.query_once("plan:predicted_labels(M, Ls)", {"M": model.name})["Ls"]
    assert "tree" not in made, made
    goal = GoalTest(model.name, (5, 5))
    rng = np.random.default_rng(11)
    worlds = [World(random_layout(rng, (5, 5), 0.3)) for _ in range(6)]
    for w in worlds[:4]:
        for pos in w.passable_cells():
            goal.observe(w.percept(pos), int(w.next_to(pos, "tree")))
    assert goal.rule() == "goal(P) :- near(P, tree, 1)."
    checked = 0
    for w in worlds[4:]:
        for start in w.passable_cells():
            p = list(w.percept(start))
            if "tree" not in p or w.next_to(start, "tree"):
                continue
            bare = ["sand" if label == "tree" else label for label in p]
            blind = plan(model.name, bare, heuristic="distance", node_cap=100000)
            assert blind["status"] == "none" and blind["exhausted"], blind
            assert blind["nodes"] == 0
            bfs = plan(model.name, bare, heuristic="none", node_cap=100000)
            assert bfs["status"] == "none" and bfs["nodes"] > 0, bfs
            seen = plan(model.name, p, heuristic="distance", node_cap=100000)
            wide = plan(model.name, p, heuristic="none", node_cap=100000)
            assert seen["status"] == wide["status"] == "found"
            assert len(seen["actions"]) == len(wide["actions"])
            checked += 1
    assert checked >= 5
    model.clear()
    goal.clear()
