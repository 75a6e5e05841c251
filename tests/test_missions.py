"""Missions in the percept (lead1/envs/missions.py, docs/minigrid.md#missions): the slots
of MiniGrid's and BabyAI's mission grammar as attributes, a goal learned for some colours
holding for an unseen one, and a reward contradicting a stored one as one message."""
import subprocess
import sys
from pathlib import Path

import minigrid  # noqa: F401  (registers the BabyAI ids)
import pytest

from lead1.agents.base import EpochStart
from lead1.envs.adapter import PerceptEnv
from lead1.envs.minigrid import COLOURS
from lead1.envs.missions import MISSION_ATTRIBUTES, MissionFilter, mission_slots
from lead1.envs.registration import make
from lead1.errors import InputError
from lead1.model.vocabulary import Vocabulary
from lead1.runs.trial import make_agent, run_trial

LEAD1 = [str(Path(sys.executable).with_name("lead1"))]
MISSION_ENV_ATTRIBUTES = ("carrying",) + MISSION_ATTRIBUTES + ("last_action", "last_carrying")


@pytest.mark.parametrize("mission, slots", [
    ("go to the red door", ("go_to", "red", "door", "none", "none", "none")),
    ("go to the blue key", ("go_to", "blue", "key", "none", "none", "none")),
    ("you must fetch a purple key", ("pick_up", "purple", "key", "none", "none", "none")),
    ("go get a green ball", ("pick_up", "green", "ball", "none", "none", "none")),
    ("get a grey key", ("pick_up", "grey", "key", "none", "none", "none")),
    ("put the blue key near the purple box", ("put", "blue", "key", "none", "purple", "box")),
    ("put the green ball next to the green key", ("put", "green", "ball", "none", "green", "key")),
    ("pick up a ball", ("pick_up", "none", "ball", "none", "none", "none")),
    ("open the door on your right", ("open", "none", "door", "right", "none", "none")),
    ("go to the red object in front of you", ("go_to", "red", "none", "front", "none", "none")),
    # a BabyAI sequence: its first clause only
    ("go to the green door and go to the yellow ball",
     ("go_to", "green", "door", "none", "none", "none")),
])
def test_mission_slots_of_the_grammar(mission, slots):
    assert mission_slots(mission, COLOURS) == slots


@pytest.mark.parametrize("env_id", ["MiniGrid-GoToDoor-5x5-v0", "MiniGrid-Fetch-5x5-N2-v0",
                                    "MiniGrid-GoToObject-6x6-N2-v0",
                                    "BabyAI-GoToRedBallNoDists-v0"])
def test_mission_attributes_in_the_percept(env_id):
    penv = PerceptEnv(make(env_id))
    v = penv.vocabulary
    assert v.attributes == MISSION_ENV_ATTRIBUTES
    assert v.actions[-1] == "done" and len(v.actions) == 7
    seen = set()
    for seed in range(4):
        p, _, _ = penv.reset(seed=seed)
        assert len(p) == v.size
        tail = dict(zip(v.attributes, p[v.grid_cells:]))
        mission = penv.env.unwrapped.mission
        assert tuple(tail[a] for a in MISSION_ATTRIBUTES) == mission_slots(mission, COLOURS)
        assert tail["mission_colour"] in mission and tail["mission_type"] in mission
        assert tail["last_action"] == "none" and tail["last_carrying"] == tail["carrying"]
        assert set(p) <= set(v.labels)
        seen.add(tail["mission_colour"])
        p, *_ = penv.step("left")
        assert p[-2:] == ("left", "nothing") and p[v.grid_cells + 1:-2] == tuple(
            tail[a] for a in MISSION_ATTRIBUTES)          # the mission stays the episode's
    if env_id.startswith("MiniGrid"):
        assert len(seen) > 1                              # missions vary
    penv.close()


@pytest.mark.parametrize("env_id", ["MiniGrid-Empty-5x5-v0", "MiniGrid-DoorKey-5x5-v0"])
def test_fixed_mission_envs_keep_their_percept(env_id):
    penv = PerceptEnv(make(env_id))
    assert penv.vocabulary.attributes == ("carrying",)
    assert "done" not in penv.vocabulary.actions
    assert not {"go_to", "none"} & set(penv.vocabulary.labels)
    penv.close()


def test_last_carrying_shows_what_a_drop_ended():
    """PutNear ends an episode on a drop only when something was carried: after it,
    `carrying` is `nothing` either way, `last_carrying` tells the two drops apart."""
    penv = PerceptEnv(make("MiniGrid-PutNear-6x6-N2-v0"))
    v = penv.vocabulary
    u = penv.env.unwrapped
    penv.reset(seed=3)
    ats = lambda p: dict(zip(v.attributes, p[v.grid_cells:]))  # noqa: E731
    p, _, done = penv.step("drop")[:3]                   # nothing carried: no effect
    assert (ats(p)["last_action"], ats(p)["last_carrying"], done) == ("drop", "nothing", False)
    from minigrid.core.world_object import Key
    u.carrying = Key("red")                              # as if picked up
    p = penv.step("left")[0]
    assert ats(p)["last_carrying"] == "key_red" and ats(p)["carrying"] == "key_red"
    penv.close()


def _gotodoor(keep):
    return MissionFilter.wrap(make("MiniGrid-GoToDoor-5x5-v0"), keep)


@pytest.mark.slow
def test_goal_learned_on_some_colours_reaches_an_unseen_colour(tmp_path):
    """Trained on GoToDoor missions that never name blue, the agent's goal test relates
    the mission's colour to the door's; saved and loaded (--model-out, --model-in), it
    goes to the blue door in its first blue episodes."""
    params = {"search": "relative", "explore": "local", "plan_unknown": "keep",
              "try_unknown": 0.2}
    agent = make_agent("lead1", None, 7600, params)
    try:
        rows = run_trial(None, "lead1", 0, 7600, 40, agent=agent,
                         env=_gotodoor(lambda m: m["mission_colour"] != "blue"))
        rule = agent.goaltest.rule()
        agent.save(tmp_path / "gtd.pl")
    finally:
        agent.close()
    assert sum(r["reached"] for r in rows) >= 20
    assert "obj_" in rule and "door_" not in rule        # a relation, no door's label
    assert "attr(P, last_action, done)" in rule
    assert "obj_" in (tmp_path / "gtd.pl").read_text()
    # the test episodes: each a fresh agent from the file, no random action
    quiet = dict(params, p_rnd=0.0, try_unknown=0.0)
    reached = []
    for k in range(4):
        agent = make_agent("lead1", None, 7650 + k, quiet, model_in=tmp_path / "gtd.pl")
        try:
            reached += [r["reached"] for r in run_trial(
                None, "lead1", 0, 7650 + k, 1, agent=agent,
                env=_gotodoor(lambda m: m["mission_colour"] == "blue"))]
            assert agent.goaltest.rule() == rule
        finally:
            agent.close()
    assert reached == [True] * 4


def test_contradicting_reward_is_one_message_naming_what_differed():
    """The same grid rewarded after one percept and not after another that differs only
    in an attribute the (grid-only) goal test does not read: one InputError in labels."""
    v = Vocabulary((3, 3), ("stay", "grab"), ("empty", "key_red", "nothing"), ("carrying",))
    grid = ("empty",) * 4 + ("empty",) + ("empty",) * 4
    agent = make_agent("lead1", None, 0, {})
    try:
        agent.begin_epoch(grid + ("nothing",),
                          EpochStart(None, "reinforcement", (3, 3), 0, v.actions, v))
        agent.act(grid + ("nothing",), 0.0)
        with pytest.raises(InputError) as e:
            agent.end_epoch(grid + ("key_red",), 1.0, True)
    finally:
        agent.close()
    msg = str(e.value)
    assert msg.startswith("lead1 agent: the goal test (epoch 0, step 1;")
    assert "contradictory rewards" in msg and "reward 0 before is given reward 1 now" in msg
    assert "carrying: nothing then key_red" in msg
    assert "\n" not in msg and "error(" not in msg and "domain_error" not in msg


def test_cli_runs_gotodoor(tmp_path):
    r = subprocess.run(LEAD1 + ["run", "--env", "MiniGrid-GoToDoor-5x5-v0", "--agent", "lead1",
                                "--epochs", "5", "--seed", "7600",
                                "--out", str(tmp_path / "r.jsonl")],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert len((tmp_path / "r.jsonl").read_text().splitlines()) == 5


def test_goal_says_beside_the_object_before_on_which_side():
    """Rewards that all came with the mission's door on the agent's left, and no pair that
    tells the sides apart: the goal test says "within one step" (MiniGrid's GoToDoor
    rewards `done` on any of the four sides), not "on the left"."""
    from lead1.model.goal_test import GoalTest

    attrs = MISSION_ATTRIBUTES + ("last_action",)
    doors = tuple(f"door_{c}_closed" for c in COLOURS)
    v = Vocabulary((5, 5), ("forward", "done"),
                   ("empty", "wall", "none", "go_to", "door", *COLOURS, *doors,
                    "forward", "done"), attrs)
    gt = GoalTest("beside", v)

    def percept(door_at, colour, door_colour, last):
        grid = ["empty"] * 25
        grid[door_at] = f"door_{door_colour}_closed"
        return grid + ["go_to", colour, "door", "none", "none", "none", last]

    try:
        left, far = 11, 0                      # agent at cell 12; (0, -1); two rows up
        for c in ("red", "green"):
            gt.observe(percept(left, c, c, "done"), 1)
            gt.observe(percept(far, c, c, "done"), 0)
            gt.observe(percept(left, c, c, "forward"), 0)
        gt.observe(percept(left, "red", "green", "done"), 0)
        assert gt.rule() == ("goal(P) :- obj_within(P, 1, 1), "
                             "attr(P, last_action, done).")
    finally:
        gt.clear()


def test_goal_of_two_ways_is_two_conjunctions():
    """GoToObject rewards `done` beside the mission's object, and also after picking it up
    (the agent still beside where it was). No one conjunction covers both: from pairs
    that show both ways and nothing else, the goal test is MiniGrid's two, whatever the
    mission's colour (prolog/goal.pl: two shortest conjunctions, or else sequential
    covering; in a trial's pairs the second wrote terms of coincidences)."""
    from lead1.model.goal_test import GoalTest

    attrs = ("carrying",) + MISSION_ATTRIBUTES + ("last_action",)
    keys = tuple(f"key_{c}" for c in COLOURS)
    v = Vocabulary((5, 5), ("forward", "pickup", "done"),
                   ("empty", "wall", "nothing", "none", "go_to", "key", *COLOURS, *keys,
                    "forward", "pickup", "done"), attrs)
    gt = GoalTest("two_ways", v)

    def percept(key_at, colour, carrying, last):
        grid = ["empty"] * 25
        if key_at is not None:
            grid[key_at] = f"key_{colour}"
        return grid + [carrying, "go_to", colour, "key", "none", "none", "none", last]

    try:
        beside = 7                             # agent at cell 12: (-1, 0)
        for c, far in (("red", 0), ("green", 24), ("blue", 2)):
            gt.observe(percept(beside, c, "nothing", "done"), 1)
            gt.observe(percept(None, c, f"key_{c}", "done"), 1)
            gt.observe(percept(far, c, "nothing", "done"), 0)
            gt.observe(percept(None, c, "nothing", "done"), 0)
            gt.observe(percept(beside, c, "nothing", "forward"), 0)
            gt.observe(percept(None, c, f"key_{c}", "forward"), 0)
        assert sorted(gt.rule().splitlines()) == [
            "goal(P) :- obj_in(P, 1, carrying), attr(P, last_action, done).",
            "goal(P) :- obj_within(P, 1, 1), attr(P, last_action, done)."]
    finally:
        gt.clear()


def test_goal_probe_tests_whether_the_step_before_the_last_is_needed():
    """GoToObject rewards `done` beside the mission's object. Seed 7305's first reward came
    for `pickup, done`, so without the probe every goal test after it requires the object
    carried (and every plan picks it up first: a step more in every episode); the probe
    takes `done` alone once, is rewarded, and no clause of the goal test requires the
    pick-up any more. What the test reads instead after two or three positives is not
    asserted: it is whatever separates them from the negatives so far (MiniGrid's
    "`done` beside the object", or a coincidence such as the mission's colour), and it
    is refined by later rewards (benchmarks/README.md#the-suite). The seed was 7301 until
    a law's unreached leaves took its copies (tree_relative.pl): that run's trajectory
    changed, and it was rewarded once in its 10 episodes."""
    from lead1.envs.defaults import LEAD1_MINIGRID

    def rule(probe):
        agent = make_agent("lead1", None, 7305, {**LEAD1_MINIGRID, "goal_probe": probe})
        try:
            run_trial(None, "lead1", 0, 7305, 10, agent=agent,
                      env_id="MiniGrid-GoToObject-6x6-N2-v0")
            return agent.goaltest.rule().splitlines(), agent.stats()["goal_probes"]
        finally:
            agent.close()

    clauses, probes = rule(False)
    assert probes == 0 and clauses
    assert all("obj_in(P, 1, carrying)" in c for c in clauses)
    clauses, probes = rule(True)
    assert probes >= 1 and clauses
    assert not any("carrying" in c for c in clauses)
    assert all("attr(P, last_action, done)" in c for c in clauses)


def test_local_exploration_tries_a_neighbourhood_again_under_another_mission():
    """GoToDoor rewards `done` beside the mission's door only. With the mission's slots
    left out of what local exploration counts as tried, `done` beside each door was tried
    once under whatever mission held then, and from then on exploration had nothing new:
    random actions ended seed 7302's first 30 episodes without a reward. With them, a
    neighbourhood under another mission is new again, and the first reward comes early.
    Measured on the defaults without the full view's six learner and mission parameters
    (LEAD1_NATIVE): with them, seed 7302 is rewarded without the slots too."""
    from lead1.envs.defaults import LEAD1_NATIVE

    def rewarded(local_mission):
        agent = make_agent("lead1", None, 7302, {**LEAD1_NATIVE,
                                                 "local_mission": local_mission})
        try:
            rows = run_trial(None, "lead1", 0, 7302, 16, agent=agent,
                             env_id="MiniGrid-GoToDoor-5x5-v0")
            return [r["epoch"] for r in rows if r["reached"]]
        finally:
            agent.close()

    assert rewarded(False) == []
    assert rewarded(True)


def test_mission_tries_counts_a_key_tried_under_that_many_missions_as_tried(monkeypatch):
    # PutNear-6x6-N2 draws a mission each episode; with local_mission (a MiniGrid
    # default) an action in a neighbourhood is new under every new mission. With
    # mission_tries=1, one tried under one mission counts as tried under the next: the
    # second episode's exploration searches are told the keys the first tried, under
    # the second's mission
    import lead1.model.planner as planner
    from lead1.envs.defaults import with_env_defaults

    env = "MiniGrid-PutNear-6x6-N2-v0"
    plan = planner.plan
    searches = []

    def spy(*args, **kwargs):
        if kwargs.get("explore") == "local":
            searches.append((tuple(args[1]), set(kwargs["local"][1])))
        return plan(*args, **kwargs)

    monkeypatch.setattr(planner, "plan", spy)
    agent = make_agent("lead1", None, 7300, with_env_defaults(env, "lead1",
                                                             {"mission_tries": 1}))
    try:
        run_trial(None, "lead1", 0, 7300, 1, agent=agent, env_id=env)
        tried = set(agent._missions_of)
        first = tuple(searches[0][0][i - 1] for i in agent._mission_only)
        searches.clear()
        run_trial(None, "lead1", 0, 7301, 1, agent=agent, env_id=env)
    finally:
        agent.close()
    percept, seen = searches[0]
    mission = tuple(percept[i - 1] for i in agent._mission_only)
    assert tried and mission != first
    assert all(agent._with_mission(k, mission) in seen for k in tried)


def _putnear_pairs(seed, epochs, goal_placed):
    """PutNear-6x6-N2 with the MiniGrid defaults but the full view's six learner and
    mission parameters (LEAD1_NATIVE; with them seed 7310's first episodes toggle no
    target away) and ``goal_placed``: every percept the agent met, by episode, and the
    goal test's pairs (the percepts it was given)."""
    from lead1.envs.defaults import LEAD1_NATIVE

    return _mission_pairs("MiniGrid-PutNear-6x6-N2-v0", seed, epochs,
                          {**LEAD1_NATIVE, "goal_placed": goal_placed})


def _mission_pairs(env, seed, epochs, params):
    """``env`` run by LEAD1 with ``params``: every percept the agent met, by episode,
    the goal test's pairs (the percepts it was given) and the pairs it withheld."""
    from lead1.agents.lead1 import Lead1Agent

    agent = make_agent("lead1", None, seed, params)
    met, paired = {}, {}
    observe, pair = agent._observe, agent._observe_pair

    def spy_observe(percept, reward):
        met.setdefault(agent.epoch, []).append(tuple(percept))
        return observe(percept, reward)

    def spy_pair(test, what, percept, reward):
        if what == "goal":
            paired.setdefault(agent.epoch, []).append(tuple(percept))
        return pair(test, what, percept, reward)

    agent._observe, agent._observe_pair = spy_observe, spy_pair
    try:
        run_trial(None, "lead1", 0, seed, epochs, agent=agent, env_id=env)
        assert isinstance(agent, Lead1Agent)
        withheld = agent.stats()["pairs_withheld"]
    finally:
        agent.close()
    return met, paired, withheld


def _target_gone(percept, v) -> bool:
    """The mission's second object is in no grid cell and not carried (read here from
    the labels, independently of the agent)."""
    ats = dict(zip(v.attributes, percept[v.grid_cells:]))
    target = f"{ats['mission_type2']}_{ats['mission_colour2']}"
    return target not in percept[:v.grid_cells] and ats["carrying"] != target


def test_goal_placed_withholds_the_pairs_after_the_mission_target_has_gone():
    # PutNear rewards a drop beside where its target was placed, and a target box
    # toggled vanishes: after that no pair of the episode reaches the goal test
    v = PerceptEnv(make("MiniGrid-PutNear-6x6-N2-v0")).vocabulary
    met, paired, withheld = _putnear_pairs(7310, 6, True)
    expected, gone_episodes = {}, 0
    for epoch, percepts in met.items():
        gone = [i for i, p in enumerate(percepts) if _target_gone(p, v)]
        cut = gone[0] + 1 if gone else len(percepts)   # the first gone percept counts
        gone_episodes += bool(gone)
        expected[epoch] = percepts[:cut]
    assert gone_episodes >= 1                           # the case this test is about
    assert paired == {e: ps for e, ps in expected.items() if ps}
    assert withheld == sum(len(met[e]) - len(expected[e]) for e in met) > 0
    # without the parameter every percept is a pair
    met, paired, withheld = _putnear_pairs(7310, 6, False)
    assert paired == met and withheld == 0


def test_placed_carried_withholds_the_pairs_after_the_mission_object_is_carried():
    # GoToObject rewards `done` beside where its object was placed: once the agent has
    # carried it, no pair of the episode reaches the goal test (the first carried
    # percept counts), even after it is put down again
    from lead1.envs.defaults import LEAD1_MINIGRID

    env = "MiniGrid-GoToObject-6x6-N2-v0"
    v = PerceptEnv(make(env)).vocabulary
    params = {**LEAD1_MINIGRID, "placed_carried": True}
    met, paired, withheld = _mission_pairs(env, 7310, 3, params)

    def carried(p):
        ats = dict(zip(v.attributes, p[v.grid_cells:]))
        return ats["carrying"] == f"{ats['mission_type']}_{ats['mission_colour']}"

    expected, carried_episodes = {}, 0
    for epoch, percepts in met.items():
        held = [i for i, p in enumerate(percepts) if carried(p)]
        cut = held[0] + 1 if held else len(percepts)
        carried_episodes += bool(held) and held[0] + 1 < len(percepts)
        expected[epoch] = percepts[:cut]
    assert carried_episodes >= 1                        # the case this test is about
    assert paired == {e: ps for e, ps in expected.items() if ps}
    assert withheld == sum(len(met[e]) - len(expected[e]) for e in met) > 0
    # goal_placed alone: a carried object is not gone (GoToObject's objects are no boxes)
    met, paired, withheld = _mission_pairs(env, 7310, 3, LEAD1_MINIGRID)
    assert paired == met and withheld == 0
