"""The MiniGrid adapter (lead1/envs/minigrid.py) and LEAD1 on MiniGrid: percepts,
actions, reinforcement, BFS-optimal lengths checked against the real env, the induced goal
and failure tests, and the one-line stop in a non-deterministic world."""
import json
import subprocess
import sys
from pathlib import Path

import pytest


from lead1.envs.adapter import PerceptEnv, adapter_for  # noqa: E402
from lead1.envs.minigrid import MiniGridAdapter, optimal_plan, successor, true_state  # noqa: E402
from lead1.envs.registration import make  # noqa: E402
from lead1.envs.minigrid_view import ACTIONS  # noqa: E402

LEAD1 = [str(Path(sys.executable).with_name("lead1"))]


def test_adapter_found_with_whole_world_view_and_six_actions():
    env = make("MiniGrid-DoorKey-5x5-v0")
    a = adapter_for(env, "MiniGrid-DoorKey-5x5-v0")
    assert isinstance(a, MiniGridAdapter)
    v = a.vocabulary(env)
    assert v.shape == (9, 9) and v.attributes == ("carrying",)
    assert v.actions == ("left", "right", "forward", "pickup", "drop", "toggle")
    p, info, _ = PerceptEnv(env, a).reset(seed=3)
    assert len(p) == 82 and p[-1] == "nothing"
    assert p[40] == "empty"                      # under the agent at the centre
    assert {"wall", "goal", "key_yellow", "door_yellow_locked"} <= set(p)
    assert info.given_by == "reinforcement" and info.goal_percept is None


@pytest.mark.parametrize("env_id", ["MiniGrid-DoorKey-5x5-v0", "MiniGrid-LavaGapS5-v0",
                                    "MiniGrid-Empty-Random-6x6-v0"])
def test_optimal_plan_replayed_in_the_real_env_reaches_the_goal_exactly_then(env_id):
    env = make(env_id)
    for seed in range(5):
        env.reset(seed=seed)
        plan = optimal_plan(env)
        assert plan
        for k, a in enumerate(plan):
            _, reward, terminated, _, _ = env.step(ACTIONS.index(a))
            assert terminated == (k == len(plan) - 1)
        assert reward > 0


def test_optimal_length_of_empty_5x5_is_five():
    env = make("MiniGrid-Empty-5x5-v0")
    _, info, _ = PerceptEnv(env).reset(seed=0)
    assert info.optimal == 5          # forward, forward, right, forward, forward


def test_lava_ends_an_episode_with_reinforcement_minus_one():
    env = make("MiniGrid-LavaGapS5-v0")
    penv = PerceptEnv(env)
    penv.reset(seed=0)
    # turn until forward leads into lava (or move on), by the adapter's own dynamics
    for _ in range(40):
        state, width = true_state(env)
        for a in ACTIONS[:3]:
            if successor(width, state, a)[1] == "fail":
                p, r, terminated, _, info = penv.step(a)
                assert terminated and r == -1.0 and not info["reached"]
                assert p[40] == "lava"
                return
        penv.step("forward" if successor(width, state, "forward")[0] != state else "left")
    pytest.fail("never faced lava")


def _run(tmp_path, env_id, epochs, *params):
    out, trace, model = tmp_path / "r.jsonl", tmp_path / "t.jsonl", tmp_path / "m.pl"
    args = ["run", "--env", env_id, "--agent", "lead1", "--search", "shallowest",
            "--epochs", str(epochs), "--seed", "0", "--out", str(out), "--trace", str(trace),
            "--model-out", str(model)]
    for p in params:
        args += ["--param", p]
    r = subprocess.run(LEAD1 + args, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return [json.loads(x) for x in out.read_text().splitlines()], model


def test_goal_test_induced_from_reward_is_standing_on_the_goal(tmp_path):
    rows, model = _run(tmp_path, "MiniGrid-Empty-5x5-v0", 6)
    assert all(r["optimal"] == 5 and r["env"] == "MiniGrid-Empty-5x5-v0" for r in rows)
    assert rows[-1]["reached"]
    text = model.read_text()
    assert "goal(A) :-\n    near(A, goal, 0)." in text


def test_failure_test_is_standing_in_lava_and_plans_avoid_it():
    from lead1.runs.trial import make_agent, run_trial

    fails = []
    agent = make_agent("lead1", None, 0, {"search": "shallowest", "explore": "novelty"})
    try:
        rows = run_trial(None, "lead1", 0, 100, 20, agent=agent,
                         env_id="MiniGrid-LavaGapS5-v0",
                         on_step=lambda s: s["terminated"] and s["reward"] < 0
                         and fails.append(s["epoch"]))
        st = agent.stats()
    finally:
        agent.close()
    assert st["fail_rule"] == "goal(P) :- near(P, lava, 0)."
    assert st["goal_rule"] == "goal(P) :- near(P, goal, 0)."
    assert all(r["reached"] for r in rows[-10:])
    assert not [e for e in fails if e >= 10]


def test_non_deterministic_world_stops_with_one_line(tmp_path):
    # the paper's exploration (random): MiniGrid's default, explore=local, meets the
    # moving ball's reward contradiction first
    r = subprocess.run(LEAD1 + ["run", "--env", "MiniGrid-Dynamic-Obstacles-5x5-v0",
                                "--agent", "lead1", "--param", "explore=random",
                                "--epochs", "10", "--seed", "0",
                                "--out", str(tmp_path / "r.jsonl")],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode != 0
    lines = [x for x in r.stderr.splitlines() if x.strip()]
    assert len(lines) == 1 and "Traceback" not in r.stderr
    assert "not deterministic" in lines[0] and "differ" in lines[0]


def test_model_file_keeps_the_failure_test_as_fail_1(tmp_path):
    from lead1.runs.trial import make_agent, run_trial

    rows, model = _run(tmp_path, "MiniGrid-LavaGapS5-v0", 10, "explore=novelty")
    text = model.read_text()
    assert "fail(A) :-\n    near(A, lava, 0)." in text
    agent = make_agent("lead1", None, 0, {"search": "shallowest"}, model_in=model)
    try:
        run_trial(None, "lead1", 0, 77, 1, agent=agent, env_id="MiniGrid-LavaGapS5-v0")
        assert agent.stats()["fail_rule"] == "goal(P) :- near(P, lava, 0)."
    finally:
        agent.close()


def test_record_writes_a_gif_of_minigrid_frames(tmp_path):
    from PIL import Image

    out = tmp_path / "r.jsonl"
    r = subprocess.run(LEAD1 + ["run", "--env", "MiniGrid-Empty-5x5-v0", "--agent", "qlearning",
                                "--epochs", "1", "--seed", "0", "--out", str(out),
                                "--record", str(tmp_path / "gifs")],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    steps = json.loads(out.read_text().splitlines()[0])["actions"]
    gifs = list((tmp_path / "gifs").glob("*.gif"))
    assert len(gifs) == 1
    assert Image.open(gifs[0]).n_frames == steps + 1
