"""The MiniGrid and BabyAI suite out of the box (issue 21): defaults by kind of env
(lead1/envs/defaults.py), the optimal length of any goal by the env's own dynamics
(lead1/envs/optimal.py), BabyAI ids from the CLI, and the rows' ``optimal_note``."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from lead1.envs.defaults import LEAD1_MINIGRID, env_defaults, with_env_defaults
from lead1.envs.minigrid import optimal_plan
from lead1.envs.minigrid_view import ACTIONS
from lead1.envs.optimal import (dynamics_plan, keeps_minigrid_step, optimal, pickup_target,
                                 replay)
from lead1.envs.registration import make
from lead1.errors import InputError

LEAD1 = [sys.executable, "-m", "lead1.cli"]
INDEX = {a: i for i, a in enumerate(ACTIONS)}


# --- defaults by kind of environment ----------------------------------------------------

def test_minigrid_and_babyai_ids_get_the_minigrid_defaults_for_lead1_only():
    for env_id in ("MiniGrid-Empty-5x5-v0", "BabyAI-GoToRedBallNoDists-v0"):
        assert env_defaults(env_id, "lead1") == LEAD1_MINIGRID
        assert env_defaults(env_id, "adp") == {}
    assert LEAD1_MINIGRID["search"] == "relative" and LEAD1_MINIGRID["explore"] == "local"


def test_the_native_view_gets_the_full_views_defaults_but_its_six():
    # the six learner and mission parameters were measured on the full view only
    from lead1.envs.defaults import LEAD1_NATIVE

    full = env_defaults("MiniGrid-Empty-5x5-v0", "lead1")
    native = env_defaults("MiniGrid-Empty-5x5-v0", "lead1", view="native")
    assert native == LEAD1_NATIVE and {k: full[k] for k in native} == native
    six = {"own_first", "colour_first", "searched_laws", "mission_relations", "goal_merge",
           "goal_placed"}
    assert set(full) - set(native) == six and all(full[k] is True for k in six)
    assert with_env_defaults("MiniGrid-Empty-5x5-v0", "lead1", {"own_first": False},
                             view="native") == {**LEAD1_NATIVE, "own_first": False}


def _documented_defaults() -> dict:
    """docs/minigrid.md's table of defaults by kind of env: parameter -> the first word
    of its MiniGrid column, read as the CLI reads a --param value."""
    doc = (Path(__file__).resolve().parent.parent / "docs" / "minigrid.md").read_text()
    section = doc.split("## Defaults by kind of environment", 1)[1].split("\n## ", 1)[0]
    table = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 3 and cells[0].startswith("`") and cells[1].startswith("`"):
            word = cells[1].split("`")[1]
            table[cells[0].strip("`")] = {"true": True, "false": False}.get(word, word)
    return table


def test_the_documented_defaults_are_the_codes():
    table = _documented_defaults()
    assert table.pop("node_cap") == "0"                 # the agent's own, not an env default
    assert set(table) == set(LEAD1_MINIGRID)
    for key, value in table.items():
        default = LEAD1_MINIGRID[key]
        assert (value == default if isinstance(default, (bool, str))
                else float(value) == default), key


def test_the_papers_tasks_get_no_defaults_by_id_or_by_number():
    assert env_defaults("lead1/Task04-v0", "lead1") == {}
    assert env_defaults(None, "lead1") == {}          # lead1 run 4, a task file


def test_a_given_parameter_wins_over_the_default():
    got = with_env_defaults("MiniGrid-Empty-5x5-v0", "lead1", {"explore": "novelty"})
    assert got["explore"] == "novelty" and got["search"] == "relative"


def test_make_agent_applies_the_defaults_beneath_the_params():
    from lead1.runs.trial import make_agent

    a = make_agent("lead1", None, 0, {}, env_id="MiniGrid-Empty-5x5-v0")
    b = make_agent("lead1", None, 0, {"search": "paper"}, env_id="MiniGrid-Empty-5x5-v0")
    c = make_agent("lead1", None, 0, {})
    try:
        assert (a.config.search, a.config.explore, a.config.plan_unknown,
                a.config.try_unknown, a.config.p_rnd) == ("relative", "local", "keep", 0.2, 0)
        assert b.config.search == "paper" and b.config.explore == "local"
        assert (c.config.search, c.config.explore, c.config.p_rnd) == ("paper", "random", 0.05)
    finally:
        for x in (a, b, c):
            x.close()


def test_run_help_says_which_defaults_apply_where():
    r = subprocess.run(LEAD1 + ["run", "--help"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0
    text = " ".join(r.stdout.split())
    assert "explore=local" in text and "search=relative" in text
    assert "paper's defaults" in text


def test_contradicting_search_option_and_param_still_refused():
    r = subprocess.run(LEAD1 + ["run", "--env", "MiniGrid-Empty-5x5-v0", "--epochs", "1",
                                "--search", "paper", "--param", "search=relative"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 1 and "contradict" in r.stderr


# --- BabyAI ids ---------------------------------------------------------------------------

def test_babyai_id_runs_from_the_cli_with_optimal_lengths(tmp_path):
    out = tmp_path / "r.jsonl"
    r = subprocess.run(LEAD1 + ["run", "--env", "BabyAI-GoToRedBallNoDists-v0",
                                "--epochs", "2", "--seed", "7", "--out", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    rows = [json.loads(x) for x in out.read_text().splitlines()]
    assert len(rows) == 2 and rows[0]["env"] == "BabyAI-GoToRedBallNoDists-v0"
    assert all(isinstance(x["optimal"], int) and x["optimal"] > 0 for x in rows)
    assert "no verdict" not in r.stdout


def test_babyai_notes_of_rejected_level_draws_stay_off_stdout(capsys):
    from lead1.envs.adapter import PerceptEnv
    from lead1.envs.minigrid_native import NativeView

    # seed 8's draw of this level is rejected four times: the env itself says so ...
    make("BabyAI-GoToRedBlueBall-v0").reset(seed=8)
    assert capsys.readouterr().out.count("Sampling rejected:") == 4
    # ... the run's env does not, in either view, and the level drawn is the same
    env = PerceptEnv(make("BabyAI-GoToRedBlueBall-v0"))
    capsys.readouterr()                 # the vocabulary's first reset
    percept, epoch, _ = env.reset(seed=8)
    native = PerceptEnv(NativeView(make("BabyAI-GoToRedBlueBall-v0")))
    native.reset(seed=8)
    assert capsys.readouterr().out == ""
    assert env.env.unwrapped.mission == make_mission(8) and epoch.optimal > 0


def make_mission(seed: int) -> str:
    env = make("BabyAI-GoToRedBlueBall-v0")
    env.reset(seed=seed)
    return env.unwrapped.mission


def test_other_output_of_a_reset_still_passes(capsys):
    from lead1.envs.minigrid import quiet_reset

    class Talky:
        def reset(self, **kw):
            print("Sampling rejected: a retry")
            print("something else")
            return "obs", {}

    assert quiet_reset(Talky(), seed=1) == ("obs", {})
    assert capsys.readouterr().out == "something else\n"


def test_an_unknown_babyai_id_is_one_line():
    with pytest.raises(InputError, match="BabyAI-NoSuchLevel-v0"):
        make("BabyAI-NoSuchLevel-v0")


# --- optimal lengths ----------------------------------------------------------------------

@pytest.mark.parametrize("env_id", ["MiniGrid-DoorKey-5x5-v0", "MiniGrid-LavaGapS5-v0",
                                    "MiniGrid-Empty-Random-6x6-v0", "MiniGrid-DistShift2-v0"])
def test_the_dynamics_search_agrees_with_the_goal_square_search(env_id):
    env = make(env_id)
    assert keeps_minigrid_step(env)
    for seed in range(4):
        env.reset(seed=seed)
        d = dynamics_plan(env, INDEX)
        assert d.length == len(optimal_plan(env)) and d.method == "dynamics"


@pytest.mark.parametrize("env_id", ["MiniGrid-Unlock-v0", "MiniGrid-KeyCorridorS3R1-v0",
                                    "MiniGrid-Fetch-5x5-N2-v0", "MiniGrid-PutNear-6x6-N2-v0",
                                    "BabyAI-GoToRedBallNoDists-v0"])
def test_goals_beyond_the_goal_square_get_a_length_checked_by_replay(env_id):
    env = make(env_id)
    assert not keeps_minigrid_step(env)
    for seed in range(2):
        env.reset(seed=seed)
        best = optimal(env)
        assert best.length == len(best.plan) > 0 and best.method == "dynamics"
        assert replay(env, best.plan, INDEX) is None          # rewarded at the last action
        assert replay(env, best.plan[:-1], INDEX) is not None  # and not before
        # the search leaves the real env as it was: the same search again, the same plan
        assert optimal(env).plan == best.plan


@pytest.mark.parametrize("env_id", ["MiniGrid-UnlockPickup-v0", "MiniGrid-KeyCorridorS3R1-v0",
                                    "MiniGrid-ObstructedMaze-1Dlh-v0"])
def test_pickup_envs_are_searched_over_labels_as_short_as_over_their_dynamics(env_id):
    # ObstructedMaze-1Dlh: the door's key lies in a box, which a toggle opens
    env = make(env_id)
    for seed in range(2):
        env.reset(seed=seed)
        assert pickup_target(env) is env.unwrapped.obj is not None
        best = optimal(env, goal_square=optimal_plan)
        assert best.method == "pickup target"
        assert best.length == dynamics_plan(env, INDEX).length == len(best.plan)
        assert replay(env, best.plan, INDEX) is None


def test_the_pickup_search_marks_the_rewarded_object_not_its_label():
    # a box like UnlockPickup's rewarded one, nearer the agent: picking it up earns nothing
    from minigrid.core.world_object import Box

    env = make("MiniGrid-UnlockPickup-v0")
    env.reset(seed=1)
    u = env.unwrapped
    alone = optimal(env, goal_square=optimal_plan)
    x, y = (int(v) + d for v, d in zip(u.agent_pos, u.dir_vec))
    assert u.grid.get(x, y) is None
    u.grid.set(x, y, Box(u.obj.color))
    best = optimal(env, goal_square=optimal_plan)
    assert best.method == "pickup target" and best.length > 1
    assert replay(env, ("pickup",), INDEX) is not None      # the look-alike is not it
    assert replay(env, best.plan, INDEX) is None
    assert best.length >= alone.length


def test_lockedroom_gets_a_length_where_the_search_ran_past_its_cap():
    # seed 7303: more than 200,000 states before the search left out closing doors and
    # dropping the only key; the plan is checked by replay in the real env
    env = make("MiniGrid-LockedRoom-v0")
    env.reset(seed=7303)
    best = optimal(env, goal_square=optimal_plan)
    assert best.method == "goal square" and best.length == len(best.plan) == 47
    assert replay(env, best.plan, INDEX) is None


def test_the_search_leaves_out_only_steps_no_shortest_plan_takes():
    from lead1.envs.minigrid import _dominated

    w = 3                                        # one row: agent at x=0 facing east (0)
    door = (0, 0, 0, "key_red", ("empty", "door_red_open", "wall"))
    assert _dominated(w, door, "toggle", {})                 # closing an open door
    assert not _dominated(w, door, "forward", {})
    alone = (0, 0, 0, "key_red", ("empty", "empty", "wall"))
    assert _dominated(w, alone, "drop", {})                   # nothing else to pick up
    other = (0, 0, 0, "key_red", ("empty", "empty", "ball_blue"))
    assert not _dominated(w, other, "drop", {})               # room for the ball
    closed = (0, 0, 0, "key_red", ("empty", "door_red_closed", "wall"))
    assert not _dominated(w, closed, "toggle", {})


def test_envs_with_other_rewards_have_no_pickup_target():
    for env_id in ("MiniGrid-Unlock-v0", "MiniGrid-Fetch-5x5-N2-v0", "MiniGrid-DoorKey-5x5-v0"):
        env = make(env_id)
        env.reset(seed=0)
        assert pickup_target(env) is None


def test_the_search_leaves_the_real_env_untouched():
    env = make("MiniGrid-Unlock-v0")
    env.reset(seed=3)
    u = env.unwrapped
    before = (tuple(u.agent_pos), u.agent_dir, u.step_count, u.grid.encode().tobytes(),
              u.np_random.bit_generator.state["state"]["state"])
    optimal(env)
    assert before == (tuple(u.agent_pos), u.agent_dir, u.step_count,
                      u.grid.encode().tobytes(),
                      u.np_random.bit_generator.state["state"]["state"])


def test_a_search_past_its_state_cap_gives_none_and_says_why():
    env = make("MiniGrid-Unlock-v0")
    env.reset(seed=0)
    best = optimal(env, max_states=5)
    assert best.length is None and best.note == "no reward within 5 states searched"


def test_an_unreachable_reward_gives_none_and_says_why():
    # GoToDoor pays only for MiniGrid's 'done' action, which MiniGrid's actions 0-5 leave out
    env = make("MiniGrid-GoToDoor-5x5-v0")
    env.reset(seed=0)
    best = optimal(env)
    assert best.length is None and best.note.startswith("no rewarded step reachable")


def test_a_mission_env_is_searched_over_the_agents_actions_done_included():
    """The adapter of a mission env gives the agents ``done``; the optimal length is
    searched over those actions, so GoToDoor's rows have one (and a replayed plan)."""
    from lead1.envs.adapter import adapter_for

    env = make("MiniGrid-GoToDoor-5x5-v0")
    adapter = adapter_for(env)
    _, info = env.reset(seed=0)
    epoch = adapter.epoch_info(info)
    assert epoch.optimal is not None and epoch.optimal >= 1
    best = optimal(env, actions={"forward": 2, "left": 0, "right": 1, "done": 6})
    assert best.length == epoch.optimal and best.plan[-1] == "done"


def test_the_rows_carry_the_note_where_optimal_is_null(tmp_path):
    from lead1.runs.results import read_results, row_line

    from lead1.runs.trial import run_trial

    import lead1.envs.optimal as mod

    cap = mod.MAX_STATES
    mod.MAX_STATES = 3                  # the adapter's search stops at once
    try:
        rows = run_trial(None, "adp", 0, 5, epochs=1, env_id="MiniGrid-Unlock-v0")
    finally:
        mod.MAX_STATES = cap
    assert rows[0]["optimal"] is None
    assert rows[0]["optimal_note"] == "no reward within 3 states searched"
    f = tmp_path / "r.jsonl"
    f.write_text("".join(row_line(r) for r in rows))
    assert read_results(f)[0]["optimal_note"] == rows[0]["optimal_note"]


def test_a_note_beside_a_known_optimal_is_refused(tmp_path):
    from lead1.runs.results import read_results

    f = tmp_path / "r.jsonl"
    f.write_text(json.dumps({"task": "t", "agent": "adp", "trial": 0, "seed": 0, "epoch": 0,
                             "actions": 3, "optimal": 2, "reached": True,
                             "optimal_note": "x"}) + "\n")
    with pytest.raises(InputError, match="optimal_note"):
        read_results(f)


def test_the_adapter_uses_the_goal_square_search_only_where_the_env_keeps_minigrids_step():
    door, unlock = make("MiniGrid-DoorKey-5x5-v0"), make("MiniGrid-Unlock-v0")
    door.reset(seed=1)
    unlock.reset(seed=1)
    a = optimal(door, goal_square=optimal_plan)
    assert a.method == "goal square" and a.length == len(optimal_plan(door))
    assert optimal(unlock, goal_square=optimal_plan).method == "dynamics"


def test_the_suite_benchmark_runs_a_trial_with_the_defaults_and_times_the_search(tmp_path):
    bench = Path(__file__).resolve().parent.parent / "benchmarks" / "bench_suite.py"
    r = subprocess.run([sys.executable, str(bench), "--envs", "Empty-5x5", "--epochs", "2",
                        "--seed", "7300", "--time-limit", "120", "--out", str(tmp_path),
                        "--progress", "0"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    row = [x for x in r.stdout.splitlines() if x.startswith("| Empty-5x5 |")]
    assert len(row) == 1 and row[0].split(" | ")[2] == "2"      # 2 episodes ran
    rows = [json.loads(x) for x in
            (tmp_path / "MiniGrid-Empty-5x5-v0.7300.jsonl").read_text().splitlines()]
    assert [x["optimal"] for x in rows] == [5, 5]
    # --progress 0: a line as each episode ends, with the steps so far
    progress = [x for x in r.stderr.splitlines() if x.startswith("  ... MiniGrid-Empty-5x5")]
    assert [x.split(": ")[1].split(",")[0] for x in progress] == ["1 episode", "2 episodes"]
    assert f"{rows[0]['actions'] + rows[1]['actions']:,} steps" in progress[1]
    r = subprocess.run([sys.executable, str(bench), "--envs", "Unlock", "--optimal", "1"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0 and "| Unlock | dynamics | 1 |" in r.stdout, r.stderr


def test_a_sigterm_to_the_suite_benchmark_stops_its_trials(tmp_path):
    # each trial is its own process: before, killing the benchmark left the running
    # trial computing on, unwatched, to its end
    bench = Path(__file__).resolve().parent.parent / "benchmarks" / "bench_suite.py"
    p = subprocess.Popen([sys.executable, str(bench), "--envs", "FourRooms", "--epochs", "50",
                          "--time-limit", "600", "--out", str(tmp_path)],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    trial = []
    try:
        deadline = time.monotonic() + 120
        while not trial and time.monotonic() < deadline:
            time.sleep(0.5)
            trial = _children(p.pid)
        assert trial, "no trial process started"
        p.send_signal(signal.SIGTERM)
        assert p.wait(timeout=60) == 143
        time.sleep(1)
        assert not [c for c in trial if _alive(c)]
    finally:
        p.kill()
        for c in trial:                    # a failing run leaves none behind either
            if _alive(c):
                os.kill(c, signal.SIGKILL)


def _children(pid):
    out = subprocess.run(["ps", "-o", "pid=", "--ppid", str(pid)], capture_output=True,
                         text=True).stdout
    def is_trial(c):        # not multiprocessing's resource tracker
        try:
            with open(f"/proc/{c}/cmdline", "rb") as fh:
                cmd = fh.read()
        except FileNotFoundError:
            return False
        return b"spawn_main" in cmd and b"resource_tracker" not in cmd

    return [c for c in map(int, out.split()) if is_trial(c)]


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie (exited, not yet reaped by init) is not running
    with open(f"/proc/{pid}/stat") as fh:
        return fh.read().split(")")[-1].split()[0] != "Z"
