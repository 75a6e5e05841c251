"""LEAD1 and the baselines on Farama's MiniGrid, through the MiniGrid adapter.

    .venv/bin/python benchmarks/bench_minigrid.py [--envs Empty-5x5,LavaGapS5] [--trials 5]
        [--epochs 100] [--agents lead1-shallowest,lead1-relative,adp,qlearning] [--seed 5000]
        [--out DIR]

Protocol: per env (``MiniGrid-<name>-v0``) and agent, ``--trials`` trials, trial k seeded
``--seed + k`` (seeds from 5000 on: never used by the project's tests or training); each
trial runs ``--epochs`` episodes from that seed (MiniGrid draws a new layout per episode).
LEAD1 runs with its MiniGrid extensions, ``LEAD1_MINIGRID`` (``explore=novelty``,
``plan_unknown=keep``, ``try_unknown=0.2``; docs/minigrid.md), in each search order
(lead1-paper, lead1-shallowest, lead1-relative), and lead1-relative-local with
``explore=local`` (worlds drawn anew every episode: DoorKey-8x8). Per env and agent:
environment steps until 20 consecutive successes (the median over trials, or how many
trials got there), success rate and mean-steps ratio (mean actions / mean BFS-optimal
actions) over the last 50 episodes, episodes ending in failure (terminated without
reward: lava), seconds per trial, mean milliseconds per planner call, the process's peak
resident memory so far. Prints one Markdown table, and a line per trial on stderr;
``--out DIR`` also writes each trial's rows to ``DIR/ENV.AGENT.SEED.jsonl``.

``ppo`` and ``dqn`` (need the extra ``deep``; lead1/agents/sb3.py): SB3's PPO with RL
Baselines3 Zoo's MiniGrid hyperparameters (DQN with its CartPole ones: the Zoo has no
MiniGrid DQN), trained for the Zoo's PPO budget of 100,000 environment steps
(``--epochs`` is then not the limit); their rows are the episodes played while training.
``ppo`` steps one env (its episodes in order, the same layouts as every other agent's);
``ppo-8envs`` the Zoo's 8 copies (``n_envs``), its episodes in the order they end;
``ppo-nonorm`` one env without the Zoo's VecNormalize.
A second table gives every agent's mean MiniGrid reward (``1 - 0.9 steps / max_steps``
on reaching the goal, else 0) over the last 50 episodes beside RL Zoo's published PPO
figure for the env (:data:`RL_ZOO_PPO`).

``--zero-shot DIR``: instead, the zero-shot check. A model is learned by LEAD1 walking at
random (``p_rnd=1``: every action random; it still stores every transition and induces
goal and failure tests from the reinforcement) for 15 episodes of Empty-Random-6x6 (seed
9000) and then 15 of LavaGapS6 (seed 9100, ``--model-in`` the first), both 11 x 11 views;
then LEAD1 (default p_rnd, explore=novelty) runs 20 episodes of LavaGapS6 seeded 9500
(unseen layouts) from that model (``--model-in``). Target: >= 90% success in those 20.

Targets: LEAD1 shallowest solves each env (success >= 95%, ratio <= 1.2 over the
last 50 episodes) within 2,000 steps until 20 consecutive successes on DoorKey-5x5 and
Empty-Random-6x6 and 5,000 on the others; after its first 20 episodes at most 5% of
LavaGap episodes end in lava.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from lead1.runs.results import steps_to_streak  # noqa: E402
from lead1.runs.trial import make_agent, run_trial  # noqa: E402

ENVS = ("Empty-5x5", "Empty-Random-6x6", "LavaGapS5", "LavaGapS7", "DoorKey-5x5",
        "DoorKey-8x8", "SimpleCrossingS9N1", "DistShift1")
#: LEAD1's MiniGrid extensions, the same for its three search orders (docs/minigrid.md)
LEAD1_MINIGRID = {"explore": "novelty", "plan_unknown": "keep", "try_unknown": 0.2}
AGENTS = {"lead1-shallowest": ("lead1", {"search": "shallowest", **LEAD1_MINIGRID}),
          "lead1-paper": ("lead1", {"search": "paper", **LEAD1_MINIGRID}),
          "adp": ("adp", {}), "qlearning": ("qlearning", {}),
          "lead1-relative": ("lead1", {"search": "relative", **LEAD1_MINIGRID}),
          "lead1-relative-local": ("lead1", {"search": "relative", **LEAD1_MINIGRID,
                                             "explore": "local"}),
          # DoorKey-8x8: the cap by world (32 x 64 cells) stops 22-step plans
          "lead1-relative-local-8192": ("lead1", {"search": "relative", **LEAD1_MINIGRID,
                                                  "explore": "local", "node_cap": 8192}),
          "ppo": ("ppo", {"train_steps": 100_000}),
          "ppo-8envs": ("ppo", {"train_steps": 100_000, "n_envs": 8}),
          "ppo-nonorm": ("ppo", {"train_steps": 100_000, "normalize": "off"}),
          "dqn": ("dqn", {"train_steps": 100_000})}
#: Not in the default ``--agents`` (the extra ``deep``, and minutes per trial).
DEEP = ("ppo", "ppo-8envs", "ppo-nonorm", "dqn")
#: RL Baselines3 Zoo's PPO results (benchmark.md at commit 22e3ff24 of
#: DLR-RM/rl-baselines3-zoo): mean reward of the deterministic policy after training,
#: and the training budget in environment steps.
RL_ZOO_PPO = {"DoorKey-5x5": (0.964, "100k"), "Empty-Random-5x5": (0.968, "100k"),
              "FourRooms": (0.573, "5M")}




def trial(env_id, agent_key, seed, epochs, out: Path | None = None):
    name, params = AGENTS[agent_key]
    fails = []
    agent = make_agent(name, None, seed, dict(params))
    drives_env = getattr(agent, "drives_env", False)
    if drives_env:                 # a deep-RL trainer: its step budget is the limit
        epochs = agent.train_steps
    from lead1.envs.registration import make

    env = make(env_id)
    max_steps = env.unwrapped.max_steps
    env.close()
    t0 = time.perf_counter()
    try:
        rows = run_trial(None, name, 0, seed, epochs, agent=agent, env_id=env_id,
                         on_step=lambda s: (s["terminated"] and s["reward"] < 0
                                            and fails.append(s["epoch"])))
        plans = getattr(agent, "plan_seconds", [])
    finally:
        agent.close()
    secs = time.perf_counter() - t0
    if drives_env:                 # no on_step: a failure ends before MiniGrid's step cap
        fails = [r["epoch"] for r in rows if not r["reached"] and r["actions"] < max_steps]
    if out is not None:         # the trial's rows, one JSON line an episode
        import json

        out.mkdir(parents=True, exist_ok=True)
        (out / f"{env_id}.{agent_key}.{seed}.jsonl").write_text(
            "".join(json.dumps(r) + "\n" for r in rows))
    last = rows[-50:]
    opt = [r["optimal"] for r in last if r["optimal"]]
    return {"streak": steps_to_streak(rows),
            "success": sum(r["reached"] for r in last) / len(last),
            "ratio": statistics.mean(r["actions"] for r in last) / statistics.mean(opt),
            "fails": len(fails), "fails_after_20": len([e for e in fails if e >= 20]),
            "secs": secs, "plan_ms": 1000 * statistics.mean(plans) if plans else None,
            "reward": statistics.mean(1 - 0.9 * r["actions"] / max_steps if r["reached"]
                                      else 0.0 for r in last)}


def zero_shot(work: Path) -> int:
    """The zero-shot check (see the module docstring), through the CLI; prints the rows."""
    import json
    import subprocess

    work.mkdir(parents=True, exist_ok=True)
    exe = str(Path(sys.executable).with_name("lead1"))
    # the configuration measured (the paper's defaults but for the order and explore):
    # pinned, so that MiniGrid's defaults (lead1/envs/defaults.py) do not change it
    common = ["--agent", "lead1", "--search", "shallowest", "--param", "plan_unknown=prune",
              "--param", "try_unknown=0"]
    walk = ["--param", "p_rnd=1", "--param", "explore=random"]
    steps = [("MiniGrid-Empty-Random-6x6-v0", 9000, walk, None, "walk1.pl"),
             ("MiniGrid-LavaGapS6-v0", 9100, walk, "walk1.pl", "walk2.pl"),
             ("MiniGrid-LavaGapS6-v0", 9500, ["--param", "explore=novelty"], "walk2.pl", None)]
    for k, (env, seed, params, model_in, model_out) in enumerate(steps):
        out = work / f"rows{k}.jsonl"
        cmd = [exe, "run", "--env", env, *common, *params, "--epochs",
               "20" if model_out is None else "15", "--seed", str(seed), "--out", str(out)]
        if model_in:
            cmd += ["--model-in", str(work / model_in)]
        if model_out:
            cmd += ["--model-out", str(work / model_out)]
        t0 = time.perf_counter()
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            raise SystemExit(r.stderr)
        rows = [json.loads(x) for x in out.read_text().splitlines()]
        ratios = " ".join(f"{x['actions']}/{x['optimal']}" for x in rows)
        print(f"{env} seed {seed} {' '.join(params)}: {sum(x['reached'] for x in rows)}/"
              f"{len(rows)} reached, actions/optimal "
              f"{ratios} "
              f"({time.perf_counter() - t0:.0f} s)", flush=True)
    ok = sum(x["reached"] for x in rows) / len(rows) >= 0.9
    print(f"zero-shot target (>= 90% of the first 20): {'met' if ok else 'MISSED'}")
    return 0 if ok else 1


def peak_mb() -> float:
    """This process's peak resident memory so far, in MB (resource.getrusage; Linux
    reports kilobytes). Rows run in order in one process: a row's figure is the peak of
    everything up to and including it."""
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--envs", default=",".join(ENVS))
    ap.add_argument("--agents", default=",".join(a for a in AGENTS if a not in DEEP))
    ap.add_argument("--trials", type=int, default=5)
    ap.add_argument("--epochs", type=int, default=100)
    ap.add_argument("--seed", type=int, default=5000)
    ap.add_argument("--out", type=Path, default=None, metavar="DIR",
                    help="also write each trial's rows to DIR/ENV.AGENT.SEED.jsonl")
    ap.add_argument("--zero-shot", type=Path, default=None, metavar="DIR",
                    help="run the zero-shot check instead, its files in DIR")
    args = ap.parse_args()
    if args.zero_shot is not None:
        return zero_shot(args.zero_shot)
    print("| env | agent | trials | steps to 20 in a row (median) | success, last 50 | "
          "ratio, last 50 | failure episodes (after ep. 20) | s per trial | ms per plan | "
          "peak MB |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    rewards = []
    for e in args.envs.split(","):
        env_id = f"MiniGrid-{e}-v0"
        for a in args.agents.split(","):
            rs = []
            for k in range(args.trials):
                rs.append(trial(env_id, a, args.seed + k, args.epochs, args.out))
                r = rs[-1]
                print(f"  {e} {a} seed {args.seed + k}: streak {r['streak']}, success "
                      f"{r['success']:.0%}, ratio {r['ratio']:.2f}, {r['fails']} failures, "
                      f"{r['secs']:.0f} s", file=sys.stderr, flush=True)
            streaks = [r["streak"] for r in rs]
            solved = [s for s in streaks if s is not None]
            med = (f"{statistics.median(solved):.0f}" if len(solved) == len(rs)
                   else f"{len(solved)}/{len(rs)} trials")
            pm = [r["plan_ms"] for r in rs if r["plan_ms"] is not None]
            plan_ms = f"{statistics.mean(pm):.1f}" if pm else "-"
            print(f"| {e} | {a} | {len(rs)} | {med} | "
                  f"{statistics.mean(r['success'] for r in rs):.0%} | "
                  f"{statistics.mean(r['ratio'] for r in rs):.2f} | "
                  f"{sum(r['fails'] for r in rs)} ({sum(r['fails_after_20'] for r in rs)}) | "
                  f"{statistics.mean(r['secs'] for r in rs):.1f} | {plan_ms} | "
                  f"{peak_mb():.0f} |", flush=True)
            rewards.append((e, a, len(rs), statistics.mean(r["reward"] for r in rs)))
    print("\n| env | agent | trials | mean reward, last 50 | RL Zoo PPO (steps) |")
    print("|---|---|---|---|---|")
    for e, a, n, reward in rewards:
        zoo = "{:.3f} ({})".format(*RL_ZOO_PPO[e]) if e in RL_ZOO_PPO else "-"
        print(f"| {e} | {a} | {n} | {reward:.3f} | {zoo} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
