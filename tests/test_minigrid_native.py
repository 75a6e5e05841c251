"""LEAD1 on MiniGrid's own observation (``--view native``): the observation-only adapter
(lead1/envs/minigrid_native.py), the map the agent builds itself (lead1/agents/egomap.py,
prolog/egomap.pl), and the CLI option."""
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lead1.agents.egomap import EgoMapAgent
from lead1.envs.adapter import PerceptEnv, adapter_for
from lead1.envs.minigrid_native import (MiniGridNativeAdapter, NativeView, ObservationOnly,
                                        native_percept)
from lead1.envs.minigrid_view import minigrid_percept
from lead1.envs.registration import make
from lead1.runs.trial import agent_rng, run_trial

LEAD1 = [str(Path(sys.executable).with_name("lead1"))]
PARAMS = {"search": "relative", "explore": "local", "plan_unknown": "keep",
          "try_unknown": 0.2}


def test_observation_only_wrapper_hides_the_state():
    env = ObservationOnly(make("MiniGrid-DoorKey-5x5-v0"))
    obs, info = env.reset(seed=1)
    assert info == {} and set(obs) == {"image", "direction", "mission"}
    for name in ("agent_pos", "grid", "carrying", "width"):
        with pytest.raises(AttributeError):
            getattr(env, name)
    with pytest.raises(AttributeError):
        env.unwrapped
    assert isinstance(adapter_for(env), MiniGridNativeAdapter)


def test_native_percept_is_the_view_the_direction_and_what_is_carried():
    image = np.zeros((7, 7, 3), dtype=np.uint8)      # every cell unseen
    image[3][5] = (5, 4, 0)                          # ahead of the agent: a yellow key
    image[3][6] = (7, 0, 0)                          # the agent's own cell: a red box
    image[0][6] = (4, 1, 2)                          # far left of its row: a locked door
    p = native_percept({"image": image, "direction": 3, "mission": "m"})
    assert len(p) == 51
    assert p[5 * 7 + 3] == "key_yellow" and p[6 * 7] == "door_green_locked"
    assert p[-2:] == ("box_red", "north")
    assert p.count("unseen") == 46


def test_agent_under_an_observation_only_env_acts_as_with_the_judge():
    """The agent gets nothing but the observation: under ObservationOnly (no state at
    all) it takes exactly the actions it takes under NativeView (which also tells the
    runner the optimal length), episode after episode, and reaches the goal."""
    def run(env):
        agent = EgoMapAgent(None, agent_rng(3), map_size=9, **PARAMS)
        actions = []
        try:
            rows = run_trial(None, "lead1", 0, 3, 6, agent=agent, env=env,
                             on_step=lambda s: actions.append(s["action"]))
        finally:
            agent.close()
        return rows, actions

    hidden_rows, hidden = run(ObservationOnly(make("MiniGrid-Empty-5x5-v0")))
    judged_rows, judged = run(NativeView(make("MiniGrid-Empty-5x5-v0")))
    assert hidden == judged and len(hidden) > 20
    assert [r["reached"] for r in hidden_rows] == [r["reached"] for r in judged_rows]
    assert all(r["optimal"] is None for r in hidden_rows)
    assert all(isinstance(r["optimal"], int) for r in judged_rows)
    assert sum(r["reached"] for r in hidden_rows) >= 5


def test_map_agrees_with_the_world_wherever_it_has_seen():
    """At every step, every cell of the agent's map that is not ``unseen`` holds what the
    world holds there (the env's state is read here, by the test, never by the agent),
    and the placements were mostly decided by the model's own predictions."""
    env = NativeView(make("MiniGrid-DoorKey-5x5-v0"))
    agent = EgoMapAgent(None, agent_rng(8), **PARAMS)
    checked, wrong = [0], []
    act = agent.act

    def checking_act(percept, reward):
        a = act(percept, reward)
        full, mine = minigrid_percept(env), agent._percept
        centre = (len(full) - 1) // 2
        for i in range(len(full) - 1):
            if i != centre and mine[i] != "unseen" and full[i] != "outside":
                checked[0] += 1
                if mine[i] != full[i]:
                    wrong.append((i, mine[i], full[i]))
        assert mine[-1] == full[-1]                  # carrying
        return a

    agent.act = checking_act
    try:
        rows = run_trial(None, "lead1", 0, 8, 8, agent=agent, env=env)
        counts = agent.stats()["map"]
    finally:
        agent.close()
    assert wrong == [] and checked[0] > 1000
    assert counts["predicted"] > counts["view"] > 0
    # the map passed back to each placement keeps what the agent carried (a pick-up or a
    # drop moves nothing: test_a_pick_up_in_a_bare_room_is_placed_as_no_step)
    assert len(agent.map) == agent.side ** 2 + 1 and agent.map[-1] == agent._percept[-1]
    assert any(r["reached"] for r in rows)


def test_a_pick_up_in_a_bare_room_is_placed_as_no_step():
    """Picking up the key ahead in a room of bare floor changes the view only at the cell
    ahead (floor now) and the agent's own cell (MiniGrid shows the key carried there): a
    step onto the key's cell would explain that view with nothing changed, and placed so
    the map was one row off from then on (DoorKey-16x16 native, seed 8300). What the
    agent carried before, kept with the map, tells: a pick-up moves nothing, and the map
    then agrees with the world."""
    from minigrid.core.world_object import Key
    from minigrid.envs.empty import EmptyEnv

    from lead1.model.egomap import place

    class KeyAhead(EmptyEnv):
        def _gen_grid(self, width, height):
            super()._gen_grid(width, height)
            self.put_obj(Key("yellow"), 2, 8)        # ahead of the agent, facing east

    env = KeyAhead(size=16, agent_start_pos=(1, 8), agent_start_dir=0)
    obs, _ = env.reset(seed=0)
    side = 2 * 16 - 1
    p0 = native_percept(obs)
    r0 = place(side, None, None, p0[:49], p0[-2], None, ("wall",))
    obs, *_ = env.step(env.actions.pickup)
    p1 = native_percept(obs)
    assert p1[-2] == "key_yellow" and p1[38] == "empty"
    r1 = place(side, r0["map"], None, p1[:49], p1[-2], 0, ("wall",))
    assert r1["motion"] == "stay"
    full, centre = minigrid_percept(env), (side * side) // 2
    assert all(m == f for i, (m, f) in enumerate(zip(r1["map"], full))
               if i != centre and m != "unseen" and f != "outside")
    blind = place(side, r0["map"][:-1], None, p1[:49], p1[-2], 0, ("wall",))
    assert blind["motion"] == "forward"              # the map alone cannot tell


def test_native_trace_judges_the_prediction_against_the_target(tmp_path):
    """On the map the model learns the target, where a cell seen for the first time stays
    ``unseen``: a native trace's ``actual`` is that target and its mispredicted cells are
    the prediction's differences from it; the map as the agent holds it is ``map``,
    which differs where the view showed something new."""
    out, trace = tmp_path / "r.jsonl", tmp_path / "t.jsonl"
    subprocess.run(LEAD1 + ["run", "--env", "MiniGrid-Empty-5x5-v0", "--view", "native",
                            "--epochs", "3", "--seed", "8300", "--out", str(out),
                            "--trace", str(trace)], check=True, capture_output=True)
    lines = [json.loads(x) for x in trace.read_text().splitlines()]
    assert lines and all("map" in ln for ln in lines)
    for ln in lines:
        assert ln["mispredicted_cells"] == [
            i + 1 for i, (p, a) in enumerate(zip(ln["predicted"], ln["actual"])) if p != a]
    discovered = [ln for ln in lines if ln["map"] != ln["actual"]]
    assert discovered and all(a == "unseen" for ln in discovered
                              for m, a in zip(ln["map"], ln["actual"]) if m != a)


def test_cli_run_view_native(tmp_path):
    out = tmp_path / "r.jsonl"
    r = subprocess.run(LEAD1 + ["run", "--env", "MiniGrid-Empty-5x5-v0", "--view", "native",
                                "--epochs", "3", "--seed", "8300", "--out", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    rows = [json.loads(x) for x in out.read_text().splitlines()]
    assert len(rows) == 3 and all(x["optimal"] == 5 for x in rows)
    assert "lead1 on MiniGrid-Empty-5x5-v0" in r.stdout


@pytest.mark.parametrize("env_id", ["MiniGrid-KeyCorridorS3R1-v0", "MiniGrid-MemoryS7-v0",
                                    "MiniGrid-DoorKey-5x5-v0"])
def test_native_rows_are_judged_as_the_full_views(env_id):
    """The native view's optimal length is the full view's judge on the same episode:
    a pick-up (KeyCorridor) or a step next to the matching object (Memory) has one, as
    a step onto the goal square does."""
    full, native = PerceptEnv(make(env_id)), PerceptEnv(NativeView(make(env_id)))
    for seed in (8300, 8301, 8302):
        _, full_info, _ = full.reset(seed=seed)
        _, native_info, _ = native.reset(seed=seed)
        assert isinstance(full_info.optimal, int) and full_info.optimal > 0
        assert native_info.optimal == full_info.optimal, (env_id, seed)


def test_the_native_view_runs_with_its_own_defaults(monkeypatch):
    # the full view's six learner and mission parameters were measured on it alone: a
    # native run gets the native adapter's defaults, and a --param still wins
    from lead1.agents import egomap
    from lead1.envs.defaults import LEAD1_NATIVE
    from lead1.runs.trial import run_trials

    given = []
    init = egomap.EgoMapAgent.__init__

    def spy(self, task, rng, **params):
        given.append(params)
        init(self, task, rng, **params)

    monkeypatch.setattr(egomap.EgoMapAgent, "__init__", spy)
    for params in (None, {"own_first": True}):
        run_trials(None, "lead1", 1, 1, 8300, params=params,
                   env_id="MiniGrid-Empty-5x5-v0", view="native")
    assert {k: given[0][k] for k in LEAD1_NATIVE} == LEAD1_NATIVE
    assert "own_first" not in given[0] and given[1]["own_first"] is True


def test_cli_view_native_needs_a_minigrid_env():
    r = subprocess.run(LEAD1 + ["run", "1", "--view", "native", "--epochs", "1"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 1
    assert r.stderr.strip() == ("lead1: error: --view native: only with --env (a MiniGrid "
                                "id), without --record")
    r = subprocess.run(LEAD1 + ["run", "--env", "lead1/Task01-v0", "--view", "native",
                                "--epochs", "1"], capture_output=True, text=True, timeout=600)
    assert r.returncode == 1
    assert "--view native: only for MiniGrid envs" in r.stderr


def test_native_vocabulary_is_the_7x7_view():
    env = NativeView(make("MiniGrid-DoorKey-8x8-v0"))
    v = PerceptEnv(env).vocabulary
    assert v.shape == (7, 7) and v.attributes == ("carrying", "direction")
    assert v.map_size == 15 and "unseen" in v.labels


def test_frontier_counts_the_cells_minigrids_own_view_would_show():
    """The planner's frontier (``frontier`` param) scores a pose by the never-seen cells
    its next view shows; which cells a view shows is MiniGrid's own ``process_vis``, with
    never-seen cells taken as hiding what lies behind them. Over random windows the
    planner's count is the one MiniGrid's rule gives, and the agent's own cell (never
    seen in the map: MiniGrid shows what it carries there) never counts."""
    from minigrid.core.grid import Grid
    from minigrid.core.world_object import Door, Lava, Wall

    from lead1.model.bridge import query_once
    from lead1.model.egomap import window

    side = 13
    win = window(side)
    assert len(win) == 49 and win[45] == (side // 2) * side + side // 2 + 1
    rng = np.random.default_rng(0)
    kinds = ["empty", "empty", "empty", "wall", "lava", "unseen", "door_red_closed",
             "door_red_open"]
    counted = []
    for _ in range(200):
        view = [kinds[k] for k in rng.integers(0, len(kinds), 49)]
        view[45] = "unseen"
        grid = Grid(7, 7)
        for k, lab in enumerate(view):
            i, j = k % 7, k // 7
            obj = {"wall": Wall(), "unseen": Wall(), "lava": Lava(),
                   "door_red_closed": Door("red", is_open=False),
                   "door_red_open": Door("red", is_open=True)}.get(lab)
            if (i, j) != (3, 6) and obj is not None:
                grid.set(i, j, obj)
        mask = grid.process_vis((3, 6))
        want = sum(1 for k, lab in enumerate(view)
                   if k != 45 and lab == "unseen" and mask[k % 7, k // 7])
        cells = ["unseen"] * (side * side) + ["nothing"]
        for k, lab in enumerate(view):
            cells[win[k] - 1] = lab
        got = query_once("maplist(atom_string, _As, L), _S =.. [p|_As], "
                         "_WT =.. [w|W], plan:frontier_score(fs(unseen, [wall, door_red_closed],"
                         " _WT, 1, best(0, [])), whole, _S, N)", {"L": cells, "W": win})["N"]
        assert got == want
        counted.append(want)
    assert max(counted) > 3 and min(counted) == 0      # the windows tell rules apart


def test_map_agent_drops_a_reward_its_map_cannot_explain():
    """On the map a reward can depend on a cue the agent has not looked at this episode
    (MemoryS7: the start room's object, behind it at the start), so a pair whose reward
    contradicts a stored one is dropped and counted (``reward_contradictions``), the
    stored pairs as they were; on a full view the same pair stops the agent (the world is
    not what LEAD1 assumes)."""
    from lead1.errors import InputError

    agent = EgoMapAgent(None, agent_rng(3), **PARAMS)
    try:
        run_trial(None, "lead1", 0, 3, 1, agent=agent,
                  env=NativeView(make("MiniGrid-Empty-5x5-v0")))
        inner = agent.inner
        percept = list(agent._percept)
        percept[0] = "lava" if percept[0] != "lava" else "wall"      # a map never stored
        before = inner.goaltest.counts()
        inner._observe_pair(inner.goaltest, "goal", percept, 1)
        assert inner.goaltest.counts() == (before[0] + 1, before[1])
        assert inner._observe_pair(inner.goaltest, "goal", percept, 0) is False
        assert inner.goaltest.counts() == (before[0] + 1, before[1])
        assert agent.stats()["reward_contradictions"] == 1
        with pytest.raises(InputError, match="contradictory rewards"):
            super(type(inner), inner)._observe_pair(inner.goaltest, "goal", percept, 0)
    finally:
        agent.close()


def test_memory_goal_relates_the_object_ahead_to_the_one_seen(tmp_path):
    """MemoryS7 on the map (``goal_twins``, on by default there): the goal test learned
    from reward relates the object ahead to the start room's object of its kind
    (``twin``), one clause for keys and balls and either side, and the failure test is
    its negation; the model file says so in plain Prolog."""
    model = tmp_path / "m.pl"
    r = subprocess.run(LEAD1 + ["run", "--env", "MiniGrid-MemoryS7-v0", "--view", "native",
                                "--epochs", "40", "--seed", "8301", "--out",
                                str(tmp_path / "r.jsonl"), "--model-out", str(model)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    # one clause per group of lines: a clause's first line is not indented
    clauses = [" ".join(c.split())
               for c in re.split(r"\n(?=\S)", model.read_text()) if c.strip()]
    goal = [c for c in clauses if c.startswith("goal(A) :-")]
    fail = [c for c in clauses if c.startswith("fail(A) :-")]
    assert goal == ["goal(A) :- twin(A, -1, 0), at(A, 2, 0, empty)."], goal
    assert fail == ["fail(A) :- no_twin(A, -1, 0), at(A, -1, 1, wall), at(A, 4, 0, wall)."], fail
    # the rules docs/minigrid.md quotes for this run
    doc = (Path(__file__).resolve().parent.parent / "docs" / "minigrid.md").read_text()
    assert all(c in doc for c in goal + fail)


@pytest.mark.parametrize("view, goal_twins, expected", [
    ("native", None, True), ("native", "off", False), ("full", None, False),
    ("full", "on", True)])
def test_twin_features_where_goal_twins_says(view, goal_twins, expected):
    """``goal_twins="map"`` (the default) gives the goal and failure tests twin features
    on the agent's own map only; "on" and "off" everywhere and nowhere."""
    from lead1.agents.lead1 import Lead1Agent
    from lead1.model import bridge

    params = dict(PARAMS, **({"goal_twins": goal_twins} if goal_twins else {}))
    env = make("MiniGrid-Empty-5x5-v0")
    if view == "native":
        agent, env = EgoMapAgent(None, agent_rng(3), **params), NativeView(env)
        inner = agent.inner
    else:
        agent = inner = Lead1Agent(None, agent_rng(3), **params)
    try:
        run_trial(None, "lead1", 0, 3, 1, agent=agent, env=env)
        for test in (inner.goaltest, inner.failtest):
            assert bridge.query_bool("goal:twins_(M)", {"M": test.model}) is expected
    finally:
        agent.close()
