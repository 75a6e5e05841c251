"""The MiniGrid and BabyAI suite: LEAD1 with its defaults only (no parameter given), on
envs no one tuned it on.

    .venv/bin/python benchmarks/bench_suite.py [--envs ID,ID] [--trials 1] [--seed 7300]
        [--epochs 70] [--time-limit 180] [--jobs 1] [--out DIR]

Protocol: per env (a full Gymnasium id; :data:`ENVS` by default, issue 21's list and the
eight envs of ``bench_minigrid.py``), ``--trials`` trials, trial k seeded ``--seed + k``
(7300 on: seeds the project never used for tests, training or another benchmark), each
``--epochs`` episodes of ``lead1 run --env ID --agent lead1`` with no ``--param``: the
agent's parameters are the env's kind's defaults (``lead1/envs/defaults.py``). Each trial
runs in its own process (``--jobs`` at once), so its peak memory is its own; a trial
still running after ``--time-limit`` seconds is stopped at the end of its current step
and reported on the episodes it finished ("stopped"). A trial that raises reports the
error's first line.

Per env: environment steps until 20 consecutive successes (median over trials that got
there, or how many did), success and the ratio (summed actions / summed optimal, over the
episodes with an optimal length) over the last 50 episodes finished, failure episodes
(terminated without reward: lava), episodes whose optimal length is unknown (the
search's cap: ``lead1/envs/optimal.py``), seconds per trial, of them seconds spent in the
optimal-length search, and the trial process's peak resident memory (Python and
SWI-Prolog). Beside it, RL Baselines3 Zoo's PPO (:data:`RL_ZOO_PPO`): its training budget
and the mean reward of its deterministic policy (MiniGrid's ``1 - 0.9 steps/max_steps``),
with LEAD1's mean reward over the same last 50 episodes. What each observes: LEAD1 the
adapter's percept (the whole grid, agent-centred and rotated, and what it carries; no
mission text); the Zoo's PPO MiniGrid's 7 x 7 partial view and the mission, flattened by
``FlatObsWrapper``.

``--table DIR [DIR ...]``: instead, the table of the trials earlier runs recorded
(``DIR/trials.jsonl``), pooled. ``--optimal N``: instead, the optimal-length search alone (``lead1/envs/optimal.py``) on
the starts of N episodes of every env: its cost per episode and why a length is null.

Prints one Markdown table on stdout and a line per trial on stderr, and while a trial
runs a progress line at most every ``--progress`` seconds (60: episodes, steps, how many
of the last ten reached the goal, the longest run of successes); ``--out DIR`` writes
each trial's rows to ``DIR/ENV.SEED.jsonl`` and the per-trial figures to
``DIR/trials.jsonl``.
"""
from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import signal
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from lead1.runs.results import steps_to_streak  # noqa: E402

#: The suite: MiniGrid's envs, BabyAI's one-room levels, and the eight envs
#: of benchmarks/bench_minigrid.py.
ENVS = tuple(f"MiniGrid-{e}-v0" for e in (
    "Empty-5x5", "Empty-Random-6x6", "LavaGapS5", "LavaGapS7", "DoorKey-5x5", "DoorKey-8x8",
    "SimpleCrossingS9N1", "DistShift1",
    "Empty-16x16", "DoorKey-16x16", "FourRooms", "Unlock", "UnlockPickup",
    "BlockedUnlockPickup", "KeyCorridorS3R1", "KeyCorridorS3R2", "MultiRoom-N2-S4",
    "MultiRoom-N4-S5", "LavaCrossingS9N1", "SimpleCrossingS11N5", "DistShift2",
    "RedBlueDoors-6x6", "LockedRoom", "GoToDoor-5x5", "GoToObject-6x6-N2", "Fetch-5x5-N2",
    "PutNear-6x6-N2", "ObstructedMaze-1Dlhb", "ObstructedMaze-2Dlh")) + tuple(
    f"BabyAI-{e}-v0" for e in ("GoToRedBallNoDists", "GoToRedBallGrey", "GoToRedBall",
                               "GoToObj", "OpenDoor", "PickupLoc", "OneRoomS8"))
#: RL Baselines3 Zoo's PPO on MiniGrid (DLR-RM/rl-baselines3-zoo at commit 22e3ff24:
#: benchmark.md's mean reward of the deterministic policy after training, and
#: hyperparams/ppo.yml's n_timesteps; FlatObsWrapper, 8 envs, VecNormalize). None: the
#: Zoo has a budget for the env but no benchmark row.
RL_ZOO_PPO = {"DoorKey-5x5": (0.964, "100k"), "Empty-Random-5x5": (0.968, "100k"),
              "FourRooms": (0.573, "5M"), "GoToDoor-5x5": (0.525, "5M"),
              "KeyCorridorS3R1": (0.949, "500k"), "LockedRoom": (0.000, "10M"),
              "MultiRoom-N4-S5": (0.000, "10M"), "ObstructedMaze-2Dlh": (0.000, "10M"),
              "PutNear-6x6-N2": (0.612, "10M"), "RedBlueDoors-6x6": (0.860, "1M"),
              "Unlock": (0.963, "100k"), "Fetch-5x5-N2": (None, "5M")}
LAST = 50
#: seconds between a trial's progress lines (``--progress``)
PROGRESS = 60.0


class _TimeUp(Exception):
    """The trial's time limit passed (raised between two steps)."""




def _trial(env_id: str, seed: int, epochs: int, limit: float, out: str | None, q,
           params: dict, every: float = PROGRESS) -> None:
    """One trial, in its own process: its figures put on ``q``; a progress line on
    stderr when an episode ends ``every`` seconds or more after the last one."""
    import resource

    import lead1.envs.optimal as optimal_mod
    from lead1.runs.trial import make_agent, run_trial

    spent = [0.0]
    search = optimal_mod.optimal

    def timed(env, *a, **k):                  # the optimal-length search's own cost
        t = time.perf_counter()
        try:
            return search(env, *a, **k)
        finally:
            spent[0] += time.perf_counter() - t

    optimal_mod.optimal = timed
    rows, fails, error, stopped = [], [], None, False
    t0 = time.perf_counter()

    last_line = [t0]

    def on_epoch(row):
        rows.append(row)
        now = time.perf_counter()
        if now - last_line[0] >= every:
            last_line[0] = now
            print(progress_line(env_id, seed, rows, now - t0), file=sys.stderr, flush=True)

    def on_step(s):
        if s["terminated"] and s["reward"] < 0:
            fails.append(s["epoch"])
        if time.perf_counter() - t0 > limit:
            raise _TimeUp

    agent = None
    try:
        agent = make_agent("lead1", None, seed, params, env_id=env_id)   # over the defaults
        run_trial(None, "lead1", 0, seed, epochs, agent=agent, env_id=env_id,
                  on_epoch=on_epoch, on_step=on_step)
    except _TimeUp:
        stopped = True
    except Exception as e:                      # reported, not hidden: the row says it
        error = f"{type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''}"[:300]
    finally:
        if agent is not None:
            agent.close()
    secs = time.perf_counter() - t0
    if out is not None:
        d = Path(out)
        d.mkdir(parents=True, exist_ok=True)
        (d / f"{env_id}.{seed}.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    q.put({"env": env_id, "seed": seed, "rows": rows, "fails": fails, "error": error,
           "stopped": stopped, "secs": secs, "optimal_secs": spent[0],
           "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024})


def progress_line(env_id: str, seed: int, rows: list[dict], secs: float) -> str:
    """A running trial's progress: episodes and steps so far, how many of the last ten
    episodes reached the goal, and the longest run of successes yet."""
    last = rows[-10:]
    streak = best = 0
    for r in rows:
        streak = streak + 1 if r["reached"] else 0
        best = max(best, streak)
    return (f"  ... {env_id} seed {seed}: {len(rows)} episode{'s' * (len(rows) != 1)}, "
            f"{sum(r['actions'] for r in rows):,} steps, "
            f"{sum(bool(r['reached']) for r in last)} of the last {len(last)} reached, "
            f"{best} in a row at most, {secs:.0f} s")


def figures(res: dict, max_steps: int) -> dict:
    """A trial's figures from its rows (the last :data:`LAST` episodes it finished)."""
    rows = res["rows"]
    last = rows[-LAST:]
    known = [r for r in last if r["optimal"]]
    return {"env": res["env"], "seed": res["seed"], "episodes": len(rows),
            "streak": steps_to_streak(rows),
            "success": sum(r["reached"] for r in last) / len(last) if last else None,
            "ratio": (sum(r["actions"] for r in known) / sum(r["optimal"] for r in known)
                      if known else None),
            "unknown_optimal": sum(r["optimal"] is None for r in rows),
            "notes": sorted({r["optimal_note"] for r in rows if r.get("optimal_note")}),
            "fails": len(res["fails"]), "secs": res["secs"],
            "optimal_secs": res["optimal_secs"], "peak_mb": res["peak_mb"],
            "stopped": res["stopped"], "error": res["error"],
            "reward": (statistics.mean(1 - 0.9 * r["actions"] / max_steps if r["reached"]
                                       else 0.0 for r in last) if last else None)}


def run_one(env_id, seed, epochs, limit, out, params=None, every=PROGRESS):
    """A trial in a fresh process (spawned: nothing shared with this one); its figures."""
    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    p = ctx.Process(target=_trial, args=(env_id, seed, epochs, limit, out, q,
                                         params or {}, every))
    p.start()
    try:
        res = q.get(timeout=limit + 600)     # a step that never ends: give up on it
    except Exception:
        p.kill()
        res = {"env": env_id, "seed": seed, "rows": [], "fails": [], "secs": None,
               "error": "killed: no answer", "stopped": True, "optimal_secs": 0.0,
               "peak_mb": None}
    p.join()
    from lead1.envs.minigrid import quiet_reset
    from lead1.envs.registration import make

    env = make(env_id)
    quiet_reset(env, seed=seed)            # BabyAI sets max_steps at reset (and draws noisily)
    max_steps = env.unwrapped.max_steps
    env.close()
    return figures(res, max_steps)


def _short(error: str, n: int = 90) -> str:
    """An error's first words (a Prolog error quotes whole percepts); ``|`` escaped."""
    error = error.replace("|", "/").replace("`", "'")
    return error if len(error) <= n else error[:n] + " ..."


def _fmt(v, f="{:.2f}"):
    return "-" if v is None else f.format(v)


def row_of(env_id: str, fs: list[dict]) -> str:
    """One env's Markdown row from its trials' figures."""
    name = env_id.removeprefix("MiniGrid-").removesuffix("-v0")
    streaks = [f["streak"] for f in fs]
    got = [s for s in streaks if s is not None]
    streak = (f"{statistics.median(got):,.0f}" if len(got) == len(fs)
              else f"{len(got)} of {len(fs)} trials")
    ok = [f for f in fs if f["success"] is not None]
    succ = _fmt(statistics.mean(f["success"] for f in ok) if ok else None, "{:.0%}")
    rs = [f["ratio"] for f in ok if f["ratio"] is not None]
    ratio = _fmt(statistics.mean(rs) if rs else None)
    eps = "/".join(str(f["episodes"]) for f in fs)
    how = "; ".join(sorted({("stopped at the time limit" if f["stopped"] else "")
                            or _short(f["error"] or "") for f in fs} - {""}))
    secs = [f["secs"] for f in fs if f["secs"] is not None]
    osecs = [f["optimal_secs"] for f in fs]
    mem = [f["peak_mb"] for f in fs if f["peak_mb"] is not None]
    rew = [f["reward"] for f in ok if f["reward"] is not None]
    zoo = RL_ZOO_PPO.get(name)
    zoo_txt = "-" if zoo is None else f"{_fmt(zoo[0], '{:.3f}')} ({zoo[1]})"
    unknown = sum(f["unknown_optimal"] for f in fs)
    return (f"| {name} | {len(fs)} | {eps} | {streak} | {succ} | {ratio} | "
            f"{sum(f['fails'] for f in fs)} | {unknown} | "
            f"{_fmt(statistics.mean(secs) if secs else None, '{:.0f}')} | "
            f"{_fmt(statistics.mean(osecs), '{:.1f}')} | "
            f"{_fmt(max(mem) if mem else None, '{:.0f}')} | "
            f"{_fmt(statistics.mean(rew) if rew else None, '{:.3f}')} | {zoo_txt} | "
            f"{how or '-'} |")


HEAD = ("| env | trials | episodes | steps to 20 in a row (median) | success, last 50 | "
        "ratio, last 50 | failure episodes | episodes without optimal | s per trial | "
        "of them optimal search (s) | peak MB | mean reward, last 50 | RL Zoo PPO reward "
        "(budget) | notes |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")


def optimal_costs(envs, seed: int, episodes: int) -> None:
    """``--optimal N``: the optimal-length search alone, on N episodes of every env (the
    starts of episodes seeded ``seed``, ``seed + 1``, ...): its method, the lengths, how
    many are null and why, and the seconds and states per episode."""
    from lead1.envs.minigrid import optimal_plan, quiet_reset
    from lead1.envs.optimal import optimal
    from lead1.envs.registration import make

    print("| env | search | episodes | optimal lengths | null | s per episode (mean, max) "
          "| states (max) | why null |\n|---|---|---|---|---|---|---|---|")
    for env_id in envs:
        env = make(env_id)
        got = []
        for k in range(episodes):
            quiet_reset(env, seed=seed + k)
            t = time.perf_counter()
            r = optimal(env, goal_square=optimal_plan)
            got.append((r, time.perf_counter() - t))
        env.close()
        lengths = [r.length for r, _ in got if r.length is not None]
        secs = [t for _, t in got]
        notes = sorted({r.note for r, _ in got if r.note})
        name = env_id.removeprefix("MiniGrid-").removesuffix("-v0")
        span = f"{min(lengths)}-{max(lengths)}" if lengths else "-"
        states = max(r.states for r, _ in got) or "-"    # the label searches count none
        print(f"| {name} | {got[0][0].method} | {episodes} | {span} | "
              f"{episodes - len(lengths)} | {statistics.mean(secs):.2f}, {max(secs):.2f} | "
              f"{states} | {'; '.join(notes) or '-'} |", flush=True)


def table(dirs) -> int:
    """``--table DIR...``: the table of the trials several runs recorded."""
    found: dict[str, list[dict]] = {}
    for d in dirs:
        for line in (Path(d) / "trials.jsonl").read_text().splitlines():
            f = json.loads(line)
            found.setdefault(f["env"], []).append(f)
    order = [e for e in ENVS if e in found] + sorted(set(found) - set(ENVS))
    print(HEAD)
    for e in order:
        print(row_of(e, sorted(found[e], key=lambda f: f["seed"])))
    return 0


def _stop_trials_on_sigterm() -> None:
    """A SIGTERM to the benchmark stops its trials too (each is its own process, which
    would otherwise run on to its end unwatched), and the benchmark exits 143."""
    def stop(signum, frame):
        for child in mp.active_children():
            child.kill()
        os._exit(128 + signum)

    signal.signal(signal.SIGTERM, stop)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--envs", default=",".join(ENVS),
                    help="comma-separated Gymnasium ids (default: the suite)")
    ap.add_argument("--trials", type=int, default=1)
    ap.add_argument("--seed", type=int, default=7300)
    ap.add_argument("--epochs", type=int, default=70)
    ap.add_argument("--time-limit", type=float, default=180.0, metavar="S",
                    help="seconds per trial; then stopped at its next step")
    ap.add_argument("--jobs", type=int, default=1, help="trials run at once")
    ap.add_argument("--out", default=None, metavar="DIR")
    ap.add_argument("--param", action="append", default=[], metavar="KEY=VALUE",
                    help="a LEAD1 parameter over the defaults (not the suite's protocol: "
                         "for comparing a default with its alternative)")
    ap.add_argument("--progress", type=float, default=PROGRESS, metavar="S",
                    help="a running trial's progress line on stderr when an episode ends "
                         "at least S seconds after its last one (0: every episode)")
    ap.add_argument("--optimal", type=int, default=None, metavar="N",
                    help="instead, time the optimal-length search alone on N episodes "
                         "of every env")
    ap.add_argument("--table", nargs="+", default=None, metavar="DIR",
                    help="instead, print the table of the trials recorded in DIR/trials.jsonl "
                         "(several runs' --out directories pooled, envs in suite order)")
    args = ap.parse_args()
    if args.table is not None:
        return table(args.table)
    envs = [e if "-v" in e else f"MiniGrid-{e}-v0" for e in args.envs.split(",")]
    if args.optimal is not None:
        optimal_costs(envs, args.seed, args.optimal)
        return 0
    _stop_trials_on_sigterm()
    work = [(e, args.seed + k) for e in envs for k in range(args.trials)]
    from lead1.agents.params import parse_assignments

    params = parse_assignments(args.param)
    from concurrent.futures import ThreadPoolExecutor

    results: dict[str, list[dict]] = {e: [] for e in envs}
    trials_file = None if args.out is None else Path(args.out) / "trials.jsonl"
    if trials_file is not None:
        trials_file.parent.mkdir(parents=True, exist_ok=True)
    with ThreadPoolExecutor(args.jobs) as pool:
        futures = [(e, s, pool.submit(run_one, e, s, args.epochs, args.time_limit,
                                      args.out, params, args.progress)) for e, s in work]
        for e, s, fut in futures:
            f = fut.result()
            results[e].append(f)
            print(f"  {e} seed {s}: {f['episodes']} episodes, streak {f['streak']}, "
                  f"success {_fmt(f['success'], '{:.0%}')}, ratio {_fmt(f['ratio'])}, "
                  f"{f['fails']} failures, {f['unknown_optimal']} without optimal, "
                  f"{_fmt(f['secs'], '{:.0f}')} s (optimal {f['optimal_secs']:.1f} s), "
                  f"{_fmt(f['peak_mb'], '{:.0f}')} MB"
                  f"{' STOPPED' if f['stopped'] else ''}"
                  f"{' ERROR ' + f['error'] if f['error'] else ''}",
                  file=sys.stderr, flush=True)
            if trials_file is not None:
                with trials_file.open("a") as fh:
                    fh.write(json.dumps(f) + "\n")
    print(HEAD)
    for e in envs:
        print(row_of(e, results[e]), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
