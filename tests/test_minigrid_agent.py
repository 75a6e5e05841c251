"""LEAD1's MiniGrid extensions (lead1/agents/lead1.py): the relative search order, planning
through unknown cells (plan_unknown), trying actions the model cannot predict
(try_unknown) and exploring towards them (explore=unknown); each off by default, so the
paper's tasks run the paper's behaviour."""
import pytest


from lead1.agents.lead1 import Lead1Config  # noqa: E402
from lead1.errors import InputError  # noqa: E402
from lead1.runs.trial import make_agent, run_trial  # noqa: E402

EMPTY5 = "MiniGrid-Empty-5x5-v0"
DOORKEY5 = "MiniGrid-DoorKey-5x5-v0"


def test_extensions_are_off_by_default():
    c = Lead1Config()
    assert (c.search, c.explore, c.plan_unknown, c.try_unknown) == ("paper", "random",
                                                                     "prune", 0.0)


@pytest.mark.parametrize("params,field", [
    ({"try_unknown": 1.5}, "try_unknown"), ({"try_unknown": -0.1}, "try_unknown"),
    ({"try_unknown": "often"}, "try_unknown"), ({"plan_unknown": "maybe"}, "plan_unknown"),
    ({"explore": "curious"}, "explore"), ({"search": "nearest"}, "search"),
])
def test_extension_parameters_are_validated(params, field):
    with pytest.raises(InputError, match=f"'{field}'"):
        Lead1Config.from_params(params)


def test_extension_parameters_from_strings():
    c = Lead1Config.from_params({"search": "relative", "explore": "unknown",
                                 "plan_unknown": "keep", "try_unknown": "0.2"})
    assert (c.search, c.explore, c.plan_unknown, c.try_unknown) == ("relative", "unknown",
                                                                     "keep", 0.2)


def _trial(env_id, seed, epochs, params):
    agent = make_agent("lead1", None, seed, params)
    try:
        rows = run_trial(None, "lead1", 0, seed, epochs, agent=agent, env_id=env_id)
        return rows, agent.stats()
    finally:
        agent.close()


def _traced_capped(tmp_path, epochs, **params):
    """DoorKey-5x5, seed 1, the MiniGrid defaults with a node cap of 20 (world_scale
    off: not raised by the world's size) and ``params``, traced: its rows, the trace's
    lines and the agent's stats."""
    import json

    import numpy as np

    from lead1.agents.lead1 import Lead1Agent
    from lead1.envs.defaults import with_env_defaults

    path = tmp_path / ("_".join(f"{k}{v}" for k, v in params.items()) + ".jsonl")
    params = with_env_defaults(DOORKEY5, "lead1",
                               {"node_cap": 20, "world_scale": False, **params})
    with open(path, "w") as fh:
        agent = Lead1Agent(None, np.random.default_rng(1), trace=fh, **params)
        try:
            rows = run_trial(None, "lead1", 0, 1, epochs, agent=agent, env_id=DOORKEY5)
            st = agent.stats()
        finally:
            agent.close()
    return rows, [json.loads(x) for x in path.read_text().splitlines()], st


def test_relative_search_ends_empty_5x5_on_optimal_episodes():
    # the same start every episode: shallowest's forward law for the agent's cell tests a
    # proxy cell, so the shortest way's last step (onto the goal from above) is predicted
    # wrong and never taken (6 actions for 5, measured); relative's tests the cell in
    # front of the agent. No random actions (p_rnd=0): an episode lengthened by one
    # would say nothing about either law
    params = {"explore": "novelty", "plan_unknown": "keep", "p_rnd": 0.0}
    rows, _ = _trial(EMPTY5, 0, 40, {"search": "relative", **params})
    assert [r["actions"] for r in rows[-8:]] == [r["optimal"] for r in rows[-8:]] == [5] * 8
    rows, _ = _trial(EMPTY5, 0, 40, {"search": "shallowest", **params})
    assert sum(r["actions"] for r in rows[-8:]) > sum(r["optimal"] for r in rows[-8:])


def test_try_unknown_takes_only_actions_the_model_cannot_predict():
    agent = make_agent("lead1", None, 0, {"search": "relative", "explore": "novelty",
                                          "plan_unknown": "keep", "try_unknown": 1.0,
                                          "p_rnd": 0.0})
    taken = []
    choose = agent._unknown_action

    def spy(percept):
        a = choose(percept)
        if a is not None:
            taken.append(None in agent.model.predict(percept, a))
        return a

    agent._unknown_action = spy
    try:
        run_trial(None, "lead1", 0, 0, 4, agent=agent, env_id=DOORKEY5)
        n = agent.stats()["unknown_actions"]
    finally:
        agent.close()
    assert n == len(taken) > 0
    assert all(taken)


def test_try_unknown_zero_changes_nothing():
    params = {"search": "shallowest", "explore": "novelty"}
    a, _ = _trial(EMPTY5, 3, 6, params)
    b, st = _trial(EMPTY5, 3, 6, {**params, "try_unknown": 0.0})
    assert a == b and st["unknown_actions"] == 0


def test_explore_local_reaches_the_first_reward_random_walks_miss():
    # DoorKey-5x5 seed 0, 3 episodes: the paper's random exploration never reaches the
    # goal (250 steps each, measured); planning to neighbourhoods never been in (key
    # carried, door open in front, standing in the doorway, on the goal) reaches it in
    # the first episode
    params = {"search": "relative", "plan_unknown": "keep"}
    rows, st = _trial(DOORKEY5, 0, 3, {**params, "explore": "local"})
    assert rows[0]["reached"] and all(r["reached"] for r in rows)
    assert st["novelty_plans"] > 0
    rows, st = _trial(DOORKEY5, 0, 3, {**params, "explore": "random"})
    assert not any(r["reached"] for r in rows) and st["novelty_plans"] == 0


def test_explore_unknown_first_reward_on_doorkey():
    # with no goal test yet, plans lead to what the model cannot predict (a key picked
    # up, a door toggled, the goal stepped on) and the first reward comes within the
    # first episodes
    rows, st = _trial(DOORKEY5, 0, 3, {"search": "relative", "explore": "unknown",
                                        "plan_unknown": "keep"})
    assert any(r["reached"] for r in rows)
    assert st["novelty_plans"] > 0


def test_run_offers_the_relative_order(tmp_path, monkeypatch):
    # `lead1 run --search relative` reaches the agent's configuration
    from click.testing import CliRunner

    from lead1.cli import main
    seen = []
    real = Lead1Config.from_params.__func__

    def spy(cls, params):
        c = real(cls, params)
        seen.append(c.search)
        return c
    monkeypatch.setattr(Lead1Config, "from_params", classmethod(spy))
    out = tmp_path / "rows.jsonl"
    res = CliRunner().invoke(main, ["run", "--env", EMPTY5, "--agent", "lead1", "--search",
                                    "relative", "--epochs", "2", "--seed", "3",
                                    "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert len(out.read_text().splitlines()) == 2
    assert seen and set(seen) == {"relative"}


def test_a_search_that_searched_everything_is_not_repeated(monkeypatch):
    # GoToDoor-5x5 seed 7300: in episode 4 local exploration has tried every action its
    # model predicts the agent can reach; while the agent's random steps go as predicted,
    # the same search would search part of that space and find nothing again (its result
    # says `exhausted`), so it is skipped: the same episodes, fewer nodes searched
    from lead1.envs.defaults import with_env_defaults
    import lead1.model.planner as planner

    env = "MiniGrid-GoToDoor-5x5-v0"
    params = with_env_defaults(env, "lead1", {})
    rows, st = _trial(env, 7300, 6, params)
    plan = planner.plan

    def never_exhausted(*args, **kwargs):
        return {**plan(*args, **kwargs), "exhausted": False}

    monkeypatch.setattr(planner, "plan", never_exhausted)
    rows0, st0 = _trial(env, 7300, 6, params)
    assert rows == rows0
    assert st["searches_skipped"] > 0 and st0["searches_skipped"] == 0
    assert st["plan_nodes"] < st0["plan_nodes"]


def test_retry_capped_false_waits_for_a_change_after_a_capped_search(tmp_path):
    # a node cap of 20 (world_scale off: not raised by the world's size) stops most of
    # DoorKey-5x5's searches: by default (the paper's
    # control) each step without a plan searches again; with retry_capped=False a capped
    # search of a kind is not run again until a surprise, a rebuild, a re-induced test
    def run(retry):
        _, lines, st = _traced_capped(tmp_path, 4, retry_capped=retry)
        return lines, st

    def repeats(lines):
        # a capped search run again at the next step although that step went as predicted
        # and rebuilt nothing
        n = 0
        for a, b in zip(lines, lines[1:]):
            capped = {s["goal"] for s in a["searches"] if s["status"] == "capped"}
            again = {s["goal"] for s in b["searches"] if not s.get("skipped")}
            quiet = not a["mispredicted_cells"] and not a["rebuilt_trees"]
            n += bool(a["epoch"] == b["epoch"] and quiet and capped & again)
        return n

    lines, st = run(True)
    assert repeats(lines) > 0, "the cap never stopped a search twice: no test"
    lines, st_wait = run(False)
    assert repeats(lines) == 0
    assert st_wait["searches_skipped"] > st["searches_skipped"]


def test_capped_wait_skips_a_capped_search_for_that_many_quiet_steps(tmp_path):
    # capped_wait=2: a search the cap stopped is not run at the next two steps while they
    # go as predicted and rebuild nothing, and runs at the third; capped_wait=0 (the
    # default) runs it at the next step
    def runs(wait):
        _, lines, _ = _traced_capped(tmp_path, 4, capped_wait=wait)
        soon = third = 0
        for i, a in enumerate(lines):
            nxt = lines[i + 1:i + 4]
            if len(nxt) < 3 or any(x["epoch"] != a["epoch"] for x in nxt):
                continue
            quiet = [not x["mispredicted_cells"] and not x["rebuilt_trees"]
                     for x in [a, *nxt[:2]]]
            for kind in {s["goal"] for s in a["searches"] if s["status"] == "capped"}:
                ran = [any(s["goal"] == kind and not s.get("skipped") for s in x["searches"])
                       for x in nxt]
                soon += (quiet[0] and ran[0]) + (quiet[0] and quiet[1] and ran[1])
                third += all(quiet) and ran[2]
        return soon, third

    soon, _ = runs(0)
    assert soon > 0, "no capped search ran again at a quiet step: no test"
    soon, third = runs(2)
    assert soon == 0
    assert third > 0


def test_cap_rescue_runs_a_capped_goal_search_again_with_the_growing_cap(tmp_path):
    # a node cap of 20 (world_scale off) stops DoorKey-5x5's goal searches and most of its
    # exploration ones: with cap_rescue, a step whose goal search was capped and whose
    # exploration found nothing searches the goal once more with node_cap=auto's cap,
    # and plans it found are followed; without it, never
    def run(rescue):
        return _traced_capped(tmp_path, 6, cap_rescue=rescue)

    rows, lines, st = run(True)
    rescued = 0
    for line in lines:
        ss = line["searches"]
        for i, srch in enumerate(ss):
            if srch.get("rescue"):
                before = ss[:i]
                assert any(b["goal"] == "goal" and b["status"] == "capped" for b in before)
                assert all(b["status"] != "found" for b in before)
                assert srch["nodes"] > 20 or srch["status"] != "capped"
                if srch["status"] == "found":
                    rescued += 1
                    assert line["new_plan"] and not line["random"]
    assert st["rescue_searches"] > 0 and st["rescue_plans"] == rescued > 0
    rows_off, lines_off, st_off = run(False)
    assert st_off["rescue_searches"] == 0
    assert not any(s.get("rescue") for line in lines_off for s in line["searches"])
    assert sum(r["reached"] for r in rows) >= sum(r["reached"] for r in rows_off)


def test_unknown_rescue_plans_to_an_abstained_outcome_before_a_random_action(tmp_path):
    # Fetch-5x5-N2, seed 7303, the MiniGrid defaults without the full view's six learner
    # and mission parameters (LEAD1_NATIVE; with them it reaches as often either way): a grey key was once picked up with
    # a second grey key beside it, so the model abstains on what a pick-up of a grey key
    # carries; in later grey-key episodes neither the goal search nor exploration finds
    # a plan. With unknown_rescue the agent plans to that unpredicted outcome (the
    # failure test, "carrying something else", holds only by the unknown value) before
    # any random action; without, it walks at random
    import json

    from lead1.agents.lead1 import Lead1Agent
    from lead1.envs.defaults import LEAD1_NATIVE
    from lead1.runs.trial import agent_rng

    env = "MiniGrid-Fetch-5x5-N2-v0"

    def run(rescue):
        path = tmp_path / f"fetch{rescue}.jsonl"
        params = {**LEAD1_NATIVE, "unknown_rescue": rescue}
        with open(path, "w") as fh:
            agent = Lead1Agent(None, agent_rng(7303), trace=fh, **params)
            try:
                rows = run_trial(None, "lead1", 0, 7303, 55, agent=agent, env_id=env)
                st = agent.stats()
            finally:
                agent.close()
        return rows, [json.loads(x) for x in path.read_text().splitlines()], st

    rows, lines, st = run(True)
    rescued = 0
    for line in lines:
        ss = line["searches"]
        for i, srch in enumerate(ss):
            if srch["goal"] == "unpredicted":
                assert all(b["status"] != "found" for b in ss[:i])
                if srch["status"] == "found":
                    rescued += 1
                    assert line["new_plan"] and not line["random"]
    assert st["unknown_plans"] == rescued > 0
    rows_off, lines_off, st_off = run(False)
    assert st_off["unknown_plans"] == 0
    assert not any(s["goal"] == "unpredicted" for line in lines_off for s in line["searches"])
    assert sum(r["reached"] for r in rows) > sum(r["reached"] for r in rows_off)


def test_local_merge_runs_a_capped_exploration_search_again_merged(monkeypatch):
    # DoorKey-5x5 with a node cap of 60 (world_scale off): once the key has been put
    # down, exploration searches the cap stops are run again merged (local_merge, a
    # MiniGrid default), and the episode's later ones merge from the start; with
    # local_merge off, never
    from lead1.envs.defaults import with_env_defaults
    import lead1.model.planner as planner

    plan = planner.plan
    modes = []

    def spy(*args, **kwargs):
        r = plan(*args, **kwargs)
        if kwargs.get("explore") == "local":
            modes.append((kwargs["merge_movable"], r["merged"]))
        return r

    monkeypatch.setattr(planner, "plan", spy)
    capped = {"node_cap": 60, "world_scale": False}
    _, st = _trial(DOORKEY5, 1, 6, with_env_defaults(DOORKEY5, "lead1", capped))
    assert st["merged_searches"] > 0
    assert ("on_cap", True) in modes and ("always", True) in modes
    assert {m for m, _ in modes} <= {"on_cap", "always"}
    modes.clear()
    _, st = _trial(DOORKEY5, 1, 6, with_env_defaults(DOORKEY5, "lead1",
                                                     {**capped, "local_merge": False}))
    assert st["merged_searches"] == 0 and {m for m, _ in modes} == {"none"}


def test_lava_crossing_goal_searches_stay_within_the_worlds_poses(monkeypatch):
    # issue 22's 17 x 17 views: LavaCrossingS9N1 seed 7000 with the MiniGrid defaults.
    # A model that predicts the world right meets at most one state per pose (4
    # directions x the 9 x 9 world's cells; nothing to carry there), so its goal
    # searches find their plans within that many nodes. Before the relative laws read
    # the other paths' copies (commit 165d130), far cells' own trees predicted worlds
    # with walls and lava gone and cells unknown: the same run's goal searches met
    # thousands of them, the 2,890-node cap four times in the first 8 episodes (a
    # median plan of 235 ms of CPU over 30 episodes, not 3)
    from lead1.envs.defaults import with_env_defaults
    import lead1.model.planner as planner

    env = "MiniGrid-LavaCrossingS9N1-v0"
    plan = planner.plan
    goal_searches = []

    def spy(model, percept, goal_percept=None, **kwargs):
        r = plan(model, percept, goal_percept, **kwargs)
        if kwargs.get("explore") is None and kwargs.get("node_cap") != "auto":
            goal_searches.append((r["status"], r["nodes"]))
        return r

    monkeypatch.setattr(planner, "plan", spy)
    rows, _ = _trial(env, 7000, 8, with_env_defaults(env, "lead1", {}))
    assert len(goal_searches) >= 5, "too few goal searches: no test"
    poses = 4 * 9 * 9
    assert all(s == "found" and n <= poses for s, n in goal_searches), goal_searches
    assert sum(r["reached"] for r in rows) >= 6


def test_mission_relations_read_the_tries_by_what_the_mission_relates(monkeypatch):
    # GoToDoor-5x5 seed 7300, 12 episodes: with mission_relations, local exploration
    # before a goal test sends the planner the seven cells around the agent's as the
    # ring, its tries keyed by them too, and the planner answers; the first reward comes
    # no later than with the slots' words. Without it, no ring is sent.
    from lead1.envs.defaults import with_env_defaults

    rings = _spy_plans(monkeypatch, lambda kw, r: (kw.get("relate"), list(kw["local"][0]),
                                                   r["status"])
                       if kw.get("explore") == "local" else None)
    env = "MiniGrid-GoToDoor-5x5-v0"
    rows, _ = _trial(env, 7300, 12, with_env_defaults(env, "lead1",
                                                      {"mission_relations": True}))
    related = [(ring, cells) for ring, cells, _ in rings if ring is not None]
    assert related and all(len(set(ring)) == 7 for ring, _ in related)
    assert all(cells[-7:] == ring for ring, cells in related)    # tried keys hold them
    first = next(i for i, r in enumerate(rows) if r["reached"])
    rings.clear()
    plain, _ = _trial(env, 7300, 12, with_env_defaults(env, "lead1",
                                                       {"mission_relations": False}))
    assert all(ring is None for ring, _, _ in rings)
    assert first <= next(i for i, r in enumerate(plain) if r["reached"])


def test_mission_relations_leave_an_env_without_a_mission_as_it_was():
    # DoorKey-5x5 has one fixed mission, so no mission slots: the cells around the
    # agent's must not enter exploration's keys there (they made every arrangement of
    # neighbours a new try: MultiRoom-N4-S5 seed 7300 fell from 100% to 78%)
    from lead1.envs.defaults import with_env_defaults

    env = "MiniGrid-DoorKey-5x5-v0"
    rows = {on: _trial(env, 7300, 8, with_env_defaults(env, "lead1",
                                                      {"mission_relations": on}))[0]
            for on in (False, True)}
    assert [r["actions"] for r in rows[True]] == [r["actions"] for r in rows[False]]


def test_goal_merge_counts_states_differing_in_an_unread_attribute_once(monkeypatch):
    # Fetch-5x5-N2 seed 7300: every goal search gets merge_unread with goal_merge, none
    # without; the plans found are as long either way (the merge is exact)
    from lead1.envs.defaults import with_env_defaults

    calls = _spy_plans(monkeypatch, lambda kw, r: (kw["merge_unread"], r["status"],
                                                   len(r["actions"]))
                       if kw.get("explore") is None else None)
    env = "MiniGrid-Fetch-5x5-N2-v0"
    merged_rows, _ = _trial(env, 7300, 10, with_env_defaults(env, "lead1",
                                                            {"goal_merge": True}))
    assert calls and all(m for m, _, _ in calls)
    calls.clear()
    rows, _ = _trial(env, 7300, 10, with_env_defaults(env, "lead1", {"goal_merge": False}))
    assert calls and not any(m for m, _, _ in calls)
    assert [r["actions"] for r in merged_rows] == [r["actions"] for r in rows]


def _spy_plans(monkeypatch, note):
    """Every planner call from here on, through ``note(kwargs, result)``: the list of
    what it returned (None: the call is left out)."""
    import lead1.model.planner as planner

    plan = planner.plan
    notes = []

    def spy(*args, **kwargs):
        r = plan(*args, **kwargs)
        n = note(kwargs, r)
        if n is not None:
            notes.append(n)
        return r

    monkeypatch.setattr(planner, "plan", spy)
    return notes
