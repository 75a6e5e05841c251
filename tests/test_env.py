"""GridEnv: epochs, rewards, termination, truncation, seeding, solvable generation.

Most tests drive it as the agents do, in percepts and action names through its adapter
(:class:`Named`); tests/test_gym.py drives it as Gymnasium does."""
from __future__ import annotations

import dataclasses

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lead1.envs.adapter import PerceptEnv
from lead1.envs.grid_env import GridEnv as _GridEnv
from lead1.errors import InputError
from lead1.envs.tasks import StartSpec, load_task
from lead1.envs.world import ACTIONS, OBSTACLES

TASKS = {n: load_task(n) for n in range(1, 11)}


class Named:
    """A GridEnv in percepts and action names: ``reset() -> (percept, info)``."""

    def __init__(self, task, seed=None):
        self.env = _GridEnv(task, seed=seed)
        self._p = PerceptEnv(self.env)
        self.np_random = self.env.np_random
        self.view_shape = self.env.view_shape

    def reset(self, **kw):
        percept, _, info = self._p.reset(**kw)
        self.np_random = self.env.np_random
        return percept, info

    def step(self, action):
        return self._p.step(action)


GridEnv = Named


def epochs(env, k):
    """k epochs as comparable records."""
    out = []
    for _ in range(k):
        p, info = env.reset()
        out.append((info["world"].layout, info["start"], info["goal"], info["optimal"], p))
    return out


@pytest.mark.parametrize("n", range(1, 11))
def test_reset_info_contract(n):
    env = GridEnv(TASKS[n], seed=0)
    for _ in range(20):
        percept, info = env.reset()
        world = info["world"]
        assert set(info) >= {"goal_percept", "optimal", "world", "start", "goal"}
        assert percept == world.percept(info["start"])
        assert len(percept) == env.view_shape[0] * env.view_shape[1]
        assert world.passable(info["start"])
        assert info["start"] not in info["goal_states"]
        assert info["optimal"] == world.shortest_path_length(info["start"],
                                                             info["goal_states"])
        assert info["optimal"] >= 1
        if TASKS[n].goal.mode == "predicate":
            assert info["goal"] is None and info["goal_percept"] is None
            assert info["goal_states"] == frozenset(world.goal_states("tree"))
            assert not world.next_to(info["start"], "tree")
        else:
            assert info["goal_states"] == {info["goal"]}
            assert info["goal_percept"] == world.percept(info["goal"])
            assert info["goal_percept"] != percept
            assert world.passable(info["goal"])


@pytest.mark.parametrize("n", range(1, 11))
def test_shortest_path_reaches_goal_with_reward(n):
    env = GridEnv(TASKS[n], seed=3)
    for _ in range(10):
        percept, info = env.reset()
        path = info["world"].shortest_path(info["start"], info["goal_states"])
        assert len(path) == info["optimal"]
        for k, a in enumerate(path, 1):
            percept, reward, terminated, truncated, step_info = env.step(a)
            assert step_info["steps"] == k
            assert percept == info["world"].percept(step_info["position"])
            assert terminated == (k == len(path)) and not truncated
            assert reward == (1.0 if k == len(path) else 0.0)
        if info["goal_percept"] is not None:
            assert percept == info["goal_percept"]
        with pytest.raises(RuntimeError, match="reset"):
            env.step("up")


def test_fixed_tasks_1_to_3_repeat_the_same_epoch():
    for n, optimal in ((1, 2), (2, 6), (3, 7)):
        t = TASKS[n]
        recs = epochs(GridEnv(t, seed=n), 5)
        assert len(set(recs)) == 1
        assert recs[0][1:4] == (t.start.position, t.goal.position, optimal)


def test_random_starts_cover_the_world():
    t = TASKS[4]
    env = GridEnv(t, seed=0)
    starts = {env.reset()[1]["start"] for _ in range(300)}
    cells = set(t.fixed_world().passable_cells()) - {t.goal.position}
    assert starts == cells
    env5 = GridEnv(TASKS[5], seed=0)
    goals = {env5.reset()[1]["goal"] for _ in range(300)}
    assert goals == set(TASKS[5].fixed_world().passable_cells())


def test_predicate_reward_is_next_to_tree():
    for n in (6, 9, 10):
        env = GridEnv(TASKS[n], seed=1)
        walked = 0
        for _ in range(15):
            percept, info = env.reset()
            world, pos = info["world"], info["start"]
            done = False
            while not done:
                a = ACTIONS[int(env.np_random.integers(4))] if walked % 3 else "right"
                percept, reward, terminated, truncated, step_info = env.step(a)
                walked += 1
                pos = world.step(pos, a)
                assert step_info["position"] == pos
                assert reward == (1.0 if world.next_to(pos, "tree") else 0.0)
                assert terminated == (reward == 1.0)
                done = terminated or truncated
        assert walked > 15


def test_truncation_at_step_cap():
    t = dataclasses.replace(TASKS[2], step_cap=5)
    env = GridEnv(t, seed=0)
    _, info = env.reset()
    world, pos = info["world"], info["start"]
    for k in range(1, 6):
        # any move that keeps off the goal
        a = next(a for a in ACTIONS if world.step(pos, a) != t.goal.position)
        pos = world.step(pos, a)
        _, reward, terminated, truncated, _ = env.step(a)
        assert reward == 0.0 and not terminated
        assert truncated == (k == 5)
    with pytest.raises(RuntimeError):
        env.step("up")
    env.reset()
    assert env.step("up")[3] is False  # a fresh epoch counts from 0 again


def test_blocked_move_keeps_percept():
    # task 2's world, started at (3, 2): water (2, 2) above, rock (3, 3) to the right
    t = dataclasses.replace(TASKS[2], start=StartSpec("fixed", (3, 2)))
    env = GridEnv(t, seed=0)
    percept, info = env.reset()
    for a in ("up", "right", "up"):
        p, reward, terminated, truncated, step_info = env.step(a)
        assert p == percept and step_info["position"] == (3, 2) and reward == 0.0
    p, *_ = env.step("down")
    assert p != percept


def test_bad_action():
    env = GridEnv(TASKS[1], seed=0)
    env.reset()
    with pytest.raises(InputError, match="unknown action 'jump'"):
        env.step("jump")
    with pytest.raises(InputError, match=r"action 4: expected an integer in 0\.\.3"):
        env.env.step(4)


@pytest.mark.parametrize("n", [4, 5, 6, 8, 9, 10])
def test_same_seed_same_epochs(n):
    a = epochs(GridEnv(TASKS[n], seed=11), 15)
    b = epochs(GridEnv(TASKS[n], seed=11), 15)
    c = epochs(GridEnv(TASKS[n], seed=12), 15)
    assert a == b
    assert a != c


def test_reset_seed_reseeds():
    env = GridEnv(TASKS[8], seed=1)
    epochs(env, 3)
    _, info = env.reset(seed=5)
    _, fresh = GridEnv(TASKS[8], seed=5).reset()
    assert (info["world"], info["start"], info["goal"]) == (fresh["world"], fresh["start"],
                                                            fresh["goal"])


def test_variable_worlds_change_every_epoch():
    layouts = [r[0] for r in epochs(GridEnv(TASKS[8], seed=0), 30)]
    assert len(set(layouts)) == 30


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.sampled_from([8, 9, 10]))
def test_generation_always_solvable(seed, n):
    t = TASKS[n]
    env = GridEnv(t, seed=seed)
    h, w = t.world.size
    for _ in range(3):
        percept, info = env.reset()
        world = info["world"]
        cells = [x for row in world.layout for x in row]
        assert (world.height, world.width) == (h, w)
        assert sum(x in OBSTACLES for x in cells) == round(0.3 * h * w)
        assert world.ambiguous_cells() == []
        assert info["optimal"] is not None and info["optimal"] >= 1
        assert info["start"] not in info["goal_states"]
        if t.goal.mode == "predicate":
            assert "tree" in cells
            assert all(world.next_to(g, "tree") for g in info["goal_states"])
        else:
            assert world.passable(info["goal"])


def test_variable_layouts_with_repeating_views_are_redrawn():
    """In a 2x3 world of passable labels, layouts that repeat under a shift are common;
    the env redraws them, so a goal percept always names one cell."""
    from lead1.envs.tasks import parse_task

    t = parse_task('''name = "tiny"
epochs = 1
[world]
kind = "variable"
size = [2, 3]
obstacle_fraction = 0.0
[start]
mode = "random"
[goal]
mode = "random"
given_by = "injection"
''')
    env = GridEnv(t, seed=0)
    for _ in range(100):
        _, info = env.reset()
        world = info["world"]
        assert world.ambiguous_cells() == []
        assert [p for p in world.passable_cells()
                if world.percept(p) == info["goal_percept"]] == [info["goal"]]


@pytest.mark.parametrize("topology, view, shape", [("bounded", "egocentric", (9, 9)),
                                                   ("torus", "allocentric", (5, 5)),
                                                   ("bounded", "allocentric", (5, 5))])
def test_variants_from_task_files(topology, view, shape):
    from lead1.envs.tasks import parse_task

    for n in (4, 9):
        t = dataclasses.replace(TASKS[n], world=dataclasses.replace(
            TASKS[n].world, topology=topology, view=view))
        env = GridEnv(t, seed=2)
        assert env.view_shape == shape
        for _ in range(5):
            percept, info = env.reset()
            assert len(percept) == shape[0] * shape[1]
            assert ("agent" in percept) == (view == "allocentric")
            assert ("wall" in percept) == (topology == "bounded" and view == "egocentric")
            path = info["world"].shortest_path(info["start"], info["goal_states"])
            assert len(path) == info["optimal"]
            for a in path:
                percept, reward, terminated, *_ = env.step(a)
            assert terminated and reward == 1.0
    # the same, written in a task file
    text = TASKS[4].path.read_text().replace('topology = "torus"', f'topology = "{topology}"')
    t = parse_task(text.replace('view = "egocentric"', f'view = "{view}"'), "variant.toml")
    assert (t.world.topology, t.world.view) == (topology, view)
    assert GridEnv(t, seed=0).reset()[1]["world"].view_shape == shape
