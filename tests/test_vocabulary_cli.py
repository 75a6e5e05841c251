"""A vocabulary the paper never had, end to end: learn, predict, the model file in a plain
swipl, rules show and diff, an attribute, and input that disagrees with the model file.

The transitions come from a small MiniGrid-like world simulated here (walls, lava, a goal,
a yellow door, maybe a yellow key; actions left, right, forward, pickup, drop, toggle),
seen through lead1.envs.minigrid_view's egocentric, rotated view.
"""
from __future__ import annotations

import json
import re

import numpy as np
import pytest
from click.testing import CliRunner

from conftest import plain_next
from lead1.cli import main
from lead1.envs.minigrid_view import ACTIONS, DIRECTIONS, NOTHING, egocentric_view, percept
from lead1.model.transitions import Transition, write_transitions

PASSABLE = ("empty", "goal", "lava")


def layout(lava=True, key=False):
    """A 4x5 world (rows of labels): walls around, a locked yellow door in the east
    wall, lava and a goal inside (or plain floor), maybe a yellow key."""
    g = [["wall"] * 5 for _ in range(4)]
    for y in (1, 2):
        for x in (1, 2, 3):
            g[y][x] = "empty"
    g[1][4] = "door_yellow_locked"
    g[2][3] = "lava" if lava else "empty"
    g[1][3] = "goal"
    if key:
        g[2][1] = "key_yellow"
    return g


def step(g, pos, d, carrying, action):
    """One MiniGrid step (the rules the simulated world follows); returns the new state
    and whether the episode ended."""
    g = [row[:] for row in g]
    x, y = pos
    fx, fy = DIRECTIONS[d]
    front = (x + fx, y + fy)
    f = g[front[1]][front[0]]
    if action == "left":
        d = (d - 1) % 4
    elif action == "right":
        d = (d + 1) % 4
    elif action == "forward":
        if f in PASSABLE or f.endswith("_open"):
            pos = front
    elif action == "pickup":
        if f.startswith("key_") and carrying == NOTHING:
            carrying, g[front[1]][front[0]] = f, "empty"
    elif action == "drop":
        if f == "empty" and carrying != NOTHING:
            g[front[1]][front[0]], carrying = carrying, NOTHING
    elif action == "toggle":
        if f.startswith("door_"):
            colour = f.split("_")[1]
            if f.endswith("_locked"):
                if carrying == f"key_{colour}":
                    g[front[1]][front[0]] = f"door_{colour}_open"
            elif f.endswith("_closed"):
                g[front[1]][front[0]] = f"door_{colour}_open"
            else:
                g[front[1]][front[0]] = f"door_{colour}_closed"
    done = g[pos[1]][pos[0]] in ("lava", "goal")
    return g, pos, d, carrying, done


def transitions(seed, episodes, steps, attributes=False, **world):
    rng = np.random.default_rng(seed)
    out = []
    size = None
    for _ in range(episodes):
        g = layout(**world)
        free = [(x, y) for y in range(len(g)) for x in range(len(g[0])) if g[y][x] == "empty"]
        pos = free[int(rng.integers(len(free)))]
        d, carrying = int(rng.integers(4)), NOTHING
        for _ in range(steps):
            a = ACTIONS[int(rng.integers(len(ACTIONS)))]
            p = percept(g, pos, d, carrying)
            g, pos, d, carrying, done = step(g, pos, d, carrying, a)
            n = percept(g, pos, d, carrying)
            if not attributes:
                p, n = p[:-1], n[:-1]
            size = size or int(round((len(p) - attributes) ** 0.5))
            out.append(Transition((size, size), p, a, n, attributes=("carrying",) if attributes else ()))
            if done:
                break
    return out


def learn(tmp_path, name, ts):
    data = tmp_path / f"{name}.jsonl"
    write_transitions(data, ts)
    out = tmp_path / f"{name}.pl"
    r = CliRunner().invoke(main, ["learn", str(data), "--out", str(out), "--search", "shallowest"])
    assert r.exit_code == 0, r.output
    return out


def predict(model, ts, tmp_path):
    data = tmp_path / "probe.jsonl"
    write_transitions(data, ts)
    r = CliRunner().invoke(main, ["predict", str(model), str(data)])
    assert r.exit_code == 0, r.output
    return [json.loads(line)["next"] for line in r.stdout.splitlines()], r


def words(text):
    return set(re.findall(r"[a-z_]+", text))


def test_view_is_egocentric_and_rotated():
    g = [["a", "b", "c"],
         ["d", "e", "f"],
         ["g", "h", "i"]]
    up = egocentric_view(g, (1, 1), 3)           # facing up: the grid as it is
    assert [row[1:4] for row in up[1:4]] == g
    right = egocentric_view(g, (1, 1), 0)        # facing right: f ahead, h to the right
    assert right[1][2] == "f" and right[2][3] == "h" and right[2][2] == "e"
    assert egocentric_view(g, (0, 0), 3)[0] == ["outside"] * 5
    left = egocentric_view(g, (1, 1), 2)         # facing left: d ahead, b to the right
    assert left[1][2] == "d" and left[2][3] == "b"


def test_a_non_paper_vocabulary_end_to_end(tmp_path):
    train = [t for s in range(4) for t in transitions(s, 12, 25)]
    model = learn(tmp_path, "lava", train)
    text = model.read_text()
    # the actions in the order the file first shows them (not the paper's four)
    first_seen = list(dict.fromkeys(t.action for t in train))
    assert sorted(first_seen) == sorted(ACTIONS)
    assert f"actions([{', '.join(first_seen)}])." in text
    assert "wraps(false)." in text
    labels = re.search(r"^labels\((.*)\)\.$", text, re.M).group(1)
    assert set(labels.strip("[]").split(", ")) == {"empty", "wall", "goal", "lava", "outside",
                                                    "door_yellow_locked"}
    assert not words(text) & {"up", "down"}
    # predict on unseen episodes agrees with the model file in a plain swipl
    probe = [t for s in (100, 101) for t in transitions(s, 6, 20)]
    preds, r = predict(model, probe, tmp_path)
    assert "of next cells right" in r.stderr
    right = sum(p == n for pr, t in zip(preds, probe) for p, n in zip(pr, t.next))
    assert right / sum(len(t.next) for t in probe) > 0.95
    assert plain_next(model, [(t.percept, t.action) for t in probe]) == preds
    # rules show speaks of the model's own actions, and not of wrapping
    shown = CliRunner().invoke(main, ["rules", "show", str(model), "--action", "forward"])
    assert shown.exit_code == 0, shown.output
    assert shown.output.count("\nforward:") == 1
    assert not words(shown.output) & {"up", "down", "left", "right", "wrap"}
    assert "within the view" in shown.output
    everything = CliRunner().invoke(main, ["rules", "show", str(model)])
    assert [ln.split(":")[0] for ln in everything.output.splitlines()
            if ln.split(":")[0] in ACTIONS] == first_seen
    bad = CliRunner().invoke(main, ["rules", "show", str(model), "--action", "up"])
    assert bad.exit_code == 1
    assert bad.output.startswith("lead1: error: option '--action': 'up' is not an action")
    # rules diff against a world without lava names lava
    plain = learn(tmp_path, "plain", [t for s in range(4) for t in transitions(s, 12, 25, lava=False)])
    diff = CliRunner().invoke(main, ["rules", "diff", str(model), str(plain)])
    assert diff.exit_code == 0, diff.output
    assert "lava" in diff.output.split("\n", 1)[1]
    assert re.search(r"^  cell \d+, forward: when .*lava", diff.output, re.M)


def test_an_attribute_is_learned_and_named(tmp_path):
    train = [t for s in range(6) for t in transitions(s, 10, 30, attributes=True, key=True)]
    assert any(t.next[-1] == "key_yellow" for t in train)       # the key is picked up
    model = learn(tmp_path, "key", train)
    text = model.read_text()
    assert "attributes([carrying])." in text
    n = 9 * 9
    assert f"% cell {n + 1} (attribute carrying)" in text
    probe = [t for s in (200, 201, 202) for t in transitions(s, 6, 30, attributes=True, key=True)]
    preds, _ = predict(model, probe, tmp_path)
    assert all(len(p) == n + 1 for p in preds)
    assert plain_next(model, [(t.percept, t.action) for t in probe]) == preds
    carried = [(p[-1], t.next[-1]) for p, t in zip(preds, probe) if t.action == "pickup"]
    assert carried and sum(a == b for a, b in carried) / len(carried) > 0.9
    shown = CliRunner().invoke(main, ["rules", "show", str(model), "--action", "pickup"])
    assert "attribute carrying" in shown.output
    # a transitions file without the attribute is refused against this model
    flat = tmp_path / "flat.jsonl"
    write_transitions(flat, transitions(7, 1, 3))
    r = CliRunner().invoke(main, ["predict", str(model), str(flat)])
    assert r.exit_code == 1
    assert r.output.startswith(f"lead1: error: {flat}:1: field 'attributes': []")
    assert r.output.count("\n") == 1


@pytest.mark.parametrize("change,field_name,what", [
    (lambda t: Transition(t.shape, t.percept, "jump", t.next), "action", "'jump' is not an action"),
    (lambda t: Transition(t.shape, ("key_red",) + t.percept[1:], t.action, t.next), "percept",
     "cell 1: 'key_red' is not a label"),
    (lambda t: Transition(t.shape, t.percept, t.action, ("ball_blue",) + t.next[1:]), "next",
     "'ball_blue' is not a label"),
])
def test_input_that_disagrees_with_the_model_file_is_refused(tmp_path, change, field_name, what):
    model = learn(tmp_path, "m", [t for s in range(2) for t in transitions(s, 5, 10)])
    ts = list({(t.percept, t.action): t for t in transitions(50, 2, 5)}.values())[:3]
    bad = tmp_path / "bad.jsonl"
    write_transitions(bad, ts[:2] + [change(ts[2])])
    r = CliRunner().invoke(main, ["predict", str(model), str(bad)])
    assert r.exit_code == 1
    assert r.output.startswith(f"lead1: error: {bad}:3: field '{field_name}': "), r.output
    assert what in r.output and f"of the model {model}" in r.output
    assert r.output.count("\n") == 1


def test_the_planner_uses_the_models_own_actions(prolog):
    from lead1.model.world_model import WorldModel
    from lead1.model.planner import plan
    from lead1.model.transitions import file_vocabulary

    train = [t for s in range(4) for t in transitions(s, 12, 25)]
    vocab = file_vocabulary(train)
    model = WorldModel("minigrid_plan", vocab, search="shallowest")
    model.add_many((t.percept, t.action, t.next) for t in train)
    model.learn()
    # from a start, the percept two steps on: turn right, then forward
    g = layout()
    start = percept(g, (1, 2), 3)[:-1]
    g2, pos, d, c, _ = step(g, (1, 2), 3, NOTHING, "right")
    g3, pos, d, c, _ = step(g2, pos, d, c, "forward")
    goal = percept(g3, pos, d, c)[:-1]
    r = plan(model.name, start, goal)
    assert r["status"] == "found"
    assert r["actions"] == ["right", "forward"]
    model.clear()
