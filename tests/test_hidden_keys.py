"""benchmarks/bench_hidden_keys.py: the informed and the uninformed optimum of a box env."""
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import minigrid  # noqa: F401  (registers MiniGrid's ids)

from lead1.envs.minigrid import CONTAINS, optimal_plan, true_state
from lead1.envs.optimal import pickup_target

BENCH = Path(__file__).resolve().parent.parent / "benchmarks" / "bench_hidden_keys.py"
sys.path.insert(0, str(BENCH.parent))

import bench_hidden_keys as hk  # noqa: E402

OM = "MiniGrid-ObstructedMaze-2Dlh-v0"


def _start(seed: int):
    env = gym.make(OM)
    env.reset(seed=seed)
    start, width = true_state(env, pickup_target(env))
    return env, start, width, [i for i, c in enumerate(start[4]) if CONTAINS in c]


def test_swapping_two_boxes_exchanges_their_contents_and_nothing_else():
    _, start, _, (i, j) = _start(0)
    s = hk.swapped(start, i, j)
    g0, g1 = start[4], s[4]
    assert g1[i].split(CONTAINS)[1] == g0[j].split(CONTAINS)[1]
    assert g1[j].split(CONTAINS)[1] == g0[i].split(CONTAINS)[1]
    assert [k for k in range(len(g0)) if g0[k] != g1[k]] == [i, j]
    assert s[:4] == start[:4]


def test_the_unconstrained_length_is_the_projects_optimal_and_a_first_box_never_beats_it():
    env, start, width, boxes = _start(0)
    informed = hk.first_box_plan_length(start, width)
    assert informed == len(optimal_plan(env, target=pickup_target(env)))
    firsts = [hk.first_box_plan_length(start, width, b) for b in boxes]
    assert min(firsts) == informed           # opening the right box first is optimal
    assert max(firsts) > informed            # the other box first costs the detour


def test_the_benchmark_prints_a_table_whose_uninformed_mean_is_at_least_the_informed():
    r = subprocess.run([sys.executable, str(BENCH), "--seeds", "1"], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    row = r.stdout.splitlines()[2].split("|")
    assert row[1].strip() == "ObstructedMaze-2Dlh" and row[2].strip() == "2"
    assert float(row[4]) >= float(row[3]) > 0


def test_an_env_without_a_rewarded_pick_up_is_refused_in_one_line():
    r = subprocess.run([sys.executable, str(BENCH), "--env", "MiniGrid-Empty-5x5-v0"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert r.stderr.strip() == ("bench_hidden_keys: --env MiniGrid-Empty-5x5-v0: not an "
                                "env whose reward is a pick-up")


def test_an_unknown_env_and_no_starts_are_refused_in_one_line():
    r = subprocess.run([sys.executable, str(BENCH), "--env", "Nope-v0"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert r.stderr.startswith("bench_hidden_keys: --env Nope-v0: ")
    assert len(r.stderr.strip().splitlines()) == 1
    r = subprocess.run([sys.executable, str(BENCH), "--seeds", "0"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "--seeds must be at least 1, got 0" in r.stderr
