"""What the optimal length of a box env knows that its agents cannot: which box holds which
key. ObstructedMaze-2Dlh hides its two doors' keys in two boxes of one colour, and every
agent here (LEAD1's full view, PPO's 7 x 7 one) sees a box only as a box until a
``toggle`` opens it; the optimal length (``lead1/envs/optimal.py``, the pick-up target's
search over true states) reads the boxes' contents.

    .venv/bin/python benchmarks/bench_hidden_keys.py [--env ID] [--seeds 100] [--seed 0]

Per episode start (seeds ``--seed`` to ``--seed + --seeds - 1``), ``w`` and ``w'``, the
same start with the two boxes' contents swapped (what an agent sees is the same in
both), and for each box ``b`` the fewest actions to the reward that open ``b`` before
the other box (``cost_b``, a breadth-first search over MiniGrid's rules,
:func:`lead1.envs.minigrid.successor`). An agent that cannot tell the boxes apart
does best, over the pair, with the ``b`` of least ``cost_b(w) + cost_b(w')``: that is
the **uninformed** optimum, against the env's own optimum (the **informed** one) over
the same pair. Prints a Markdown table: episodes, both means, the ratio of their sums
(the suite's ratio, summed actions over summed optimal), and how many episodes of the
uninformed optimum lie above the suite's 1.2.
"""
from __future__ import annotations

import argparse
import sys
from collections import deque

#: the most states one search visits (ObstructedMaze-2Dlh's need up to about 60,000)
CAP = 400_000


def first_box_plan_length(start, width: int, first: int | None = None) -> int | None:
    """The fewest actions from ``start`` (:func:`lead1.envs.minigrid.true_state`) to a
    rewarded step, never opening a box other than the one at grid index ``first`` while
    that one is shut (None: every box; or no reward within :data:`CAP` states)."""
    from lead1.envs.minigrid import CONTAINS, successor
    from lead1.envs.minigrid_view import ACTIONS

    seen = {start}
    frontier = deque([(start, 0)])
    while frontier:
        s, depth = frontier.popleft()
        for a in ACTIONS:
            t, outcome = successor(width, s, a)
            if outcome == "goal":
                return depth + 1
            if outcome == "fail" or t in seen:
                continue
            if first is not None and CONTAINS in s[4][first] and a == "toggle" \
                    and _opened(s[4], t[4]) not in (None, first):
                continue
            if len(seen) >= CAP:
                return None
            seen.add(t)
            frontier.append((t, depth + 1))
    return None


def _opened(before: tuple, after: tuple) -> int | None:
    """The grid index of the box a step opened (None: none)."""
    from lead1.envs.minigrid import CONTAINS

    for i, (b, a) in enumerate(zip(before, after)):
        if b != a and CONTAINS in b:
            return i
    return None


def swapped(state, i: int, j: int):
    """``state`` with the contents of the boxes at grid indices ``i`` and ``j`` swapped."""
    from lead1.envs.minigrid import CONTAINS

    g = list(state[4])
    (bi, ci), (bj, cj) = g[i].split(CONTAINS, 1), g[j].split(CONTAINS, 1)
    g[i], g[j] = bi + CONTAINS + cj, bj + CONTAINS + ci
    return (*state[:4], tuple(g))


def episode_pair(env, seed: int) -> tuple[list[int], list[int]] | None:
    """The informed and the uninformed optimum of the start ``seed`` and its swap (None:
    the start has not exactly two boxes, or a search ran past its cap)."""
    from lead1.envs.minigrid import CONTAINS, true_state
    from lead1.envs.optimal import pickup_target

    env.reset(seed=seed)
    start, width = true_state(env, pickup_target(env))
    boxes = [i for i, c in enumerate(start[4]) if CONTAINS in c]
    if len(boxes) != 2:
        return None
    pair = [start, swapped(start, *boxes)]
    informed = [first_box_plan_length(s, width) for s in pair]
    costs = [[first_box_plan_length(s, width, b) for s in pair] for b in boxes]
    if None in informed or any(None in c for c in costs):
        return None
    return informed, min(costs, key=sum)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env", default="MiniGrid-ObstructedMaze-2Dlh-v0",
                   help="a MiniGrid env whose pick-up is rewarded and whose starts hold "
                        "two boxes")
    p.add_argument("--seeds", type=int, default=100, help="how many episode starts")
    p.add_argument("--seed", type=int, default=0, help="the first start's seed")
    args = p.parse_args(argv)
    if args.seeds < 1:
        p.error(f"--seeds must be at least 1, got {args.seeds}")
    import gymnasium as gym
    import minigrid  # noqa: F401  (registers MiniGrid's ids)

    from lead1.envs.optimal import pickup_target

    try:
        env = gym.make(args.env)
    except gym.error.Error as e:
        print(f"bench_hidden_keys: --env {args.env}: {e}", file=sys.stderr)
        return 2
    env.reset(seed=args.seed)
    if pickup_target(env) is None:
        print(f"bench_hidden_keys: --env {args.env}: not an env whose reward is a pick-up",
              file=sys.stderr)
        return 2
    informed, uninformed, skipped = [], [], 0
    for seed in range(args.seed, args.seed + args.seeds):
        pair = episode_pair(env, seed)
        if pair is None:
            skipped += 1
            continue
        informed += pair[0]
        uninformed += pair[1]
    if not informed:
        print(f"bench_hidden_keys: --env {args.env}: no start of {args.seeds} holds two "
              "boxes", file=sys.stderr)
        return 2
    n = len(informed)
    above = sum(u / i > 1.2 for u, i in zip(uninformed, informed))
    print("| env | episodes | informed optimum, mean | uninformed optimum, mean | "
          "ratio of sums | episodes above 1.2 | starts left out |")
    print("|---|---|---|---|---|---|---|")
    print(f"| {args.env.removeprefix('MiniGrid-').removesuffix('-v0')} | {n} | "
          f"{sum(informed) / n:.2f} | {sum(uninformed) / n:.2f} | "
          f"{sum(uninformed) / sum(informed):.3f} | {above} ({above / n:.0%}) | {skipped} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
