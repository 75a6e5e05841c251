"""Task files: the paper's ten tasks (Table 1) as TOML, loaded and validated.

A task file (the format: ``docs/formats.md``)::

    name = "task04"
    epochs = 500
    step_cap = 200                 # optional, default 200
    [world]
    kind = "fixed"                 # or "variable" (a new random layout every epoch)
    size = [5, 5]
    layout = \"\"\"
    . . T . .
    ...\"\"\"                        # fixed worlds: rows of blank-separated characters
    obstacle_fraction = 0.3        # variable worlds only, default 0.3
    topology = "torus"             # or "bounded"; optional, default "torus"
    view = "egocentric"            # or "allocentric"; optional, default "egocentric"
    [start]
    mode = "random"                # or "fixed", with position = [row, col]
    [goal]
    mode = "fixed"                 # with position; or "random"; or "predicate", with
    position = [0, 0]              #   predicate = "next_to" and label = "tree"
    given_by = "injection"         # or "reinforcement"

Every field is checked; a bad file raises :class:`lead1.errors.InputError` with one
message naming the file, the field and what is wrong (a TOML syntax error names the line).
Fixed worlds are checked for solvability: the goal must be reachable from the start (from
every passable cell when the start is random), and no two passable cells may show the same
percept (a layout that repeats under a shift: the agent could not tell them apart).
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from lead1.errors import InputError, printable, where
from lead1.inputs import parse_toml, read_text
from lead1.envs.world import (
    LAYOUT_LABELS, LABEL_TO_CHAR, OBSTACLES, TOPOLOGIES, VIEWS, Layout, Pos, World,
    parse_layout,
)

NUM_TASKS = 10
DEFAULT_STEP_CAP = 200
DEFAULT_OBSTACLE_FRACTION = 0.3
MAX_SIZE = 50

WORLD_KINDS = ("fixed", "variable")
START_MODES = ("fixed", "random")
GOAL_MODES = ("fixed", "random", "predicate")
PREDICATES = ("next_to",)
GIVEN_BY = ("injection", "reinforcement")


@dataclass(frozen=True)
class WorldSpec:
    """``kind`` "fixed" (``layout`` every epoch) or "variable" (a random layout every epoch
    with ``obstacle_fraction`` obstacles); ``size`` is (H, W)."""

    kind: str
    size: tuple[int, int]
    layout: Layout | None
    obstacle_fraction: float | None
    topology: str = "torus"
    view: str = "egocentric"


@dataclass(frozen=True)
class StartSpec:
    """``mode`` "fixed" (at ``position``) or "random" (a passable cell every epoch)."""

    mode: str
    position: Pos | None = None


@dataclass(frozen=True)
class GoalSpec:
    """``mode`` "fixed" (the cell ``position``), "random" (a cell every epoch) or
    "predicate" (every state where ``predicate``(``label``) holds: "next_to" a tree)."""

    mode: str
    position: Pos | None
    predicate: str | None
    label: str | None
    given_by: str


@dataclass(frozen=True)
class Task:
    name: str
    epochs: int
    step_cap: int
    world: WorldSpec
    start: StartSpec
    goal: GoalSpec
    path: Path | None = None

    @property
    def number(self) -> int | None:
        """The task's number, from a name ``taskNN``; None for other names."""
        m = re.fullmatch(r"task0*(\d+)", self.name)
        return int(m.group(1)) if m else None

    def fixed_world(self) -> World:
        """The World of a fixed task (raises ValueError for a variable one)."""
        if self.world.kind != "fixed":
            raise ValueError(f"{self.name}: a variable world has no fixed layout")
        return World(self.world.layout, self.world.topology, self.world.view)

    def table_row(self) -> dict[str, str]:
        """The task's row of the paper's Table 1 (and its size and epochs)."""
        g = self.goal
        if g.mode == "predicate":
            pred = g.predicate.replace("_", " ")
            goal = f"{'fixed' if self.world.kind == 'fixed' else 'random'} ({pred} a {g.label})"
        else:
            goal = g.mode
        h, w = self.world.size
        return {
            "number": "" if self.number is None else str(self.number),
            "name": self.name,
            "environment": self.world.kind,
            "initial state": self.start.mode,
            "goal": goal,
            "goal provision": g.given_by,
            "size": f"{h}x{w}",
            "epochs": str(self.epochs),
        }


# -- finding task files ------------------------------------------------------------------
def tasks_dir() -> Path:
    """Where the shipped task files are: ``lead1/tasks_data`` in an installed package,
    ``tasks/`` at the repository root in a checkout."""
    here = Path(__file__).resolve().parent.parent      # the package: lead1/envs/..
    for d in (here / "tasks_data", here.parent / "tasks"):
        if d.is_dir():
            return d
    raise InputError(f"no task directory: looked in {here / 'tasks_data'} and "
                     f"{here.parent / 'tasks'}")


def task_paths() -> list[Path]:
    """The shipped task files, sorted by name (task01.toml ... task10.toml)."""
    return sorted(tasks_dir().glob("*.toml"))


def load_task(spec) -> Task:
    """Load and validate a task: ``spec`` is a number 1-10, a task name ("task04"), or a
    path to a TOML task file."""
    return load_task_file(task_file(spec))


def task_file(spec) -> Path:
    """The task file a task spec names: a shipped task's for a number 1-10 or a name
    ("task04"), else the path given. One InputError for anything else (a boolean, a
    number out of range, a name that is no task)."""
    if isinstance(spec, Path):
        return spec
    if isinstance(spec, bool) or not isinstance(spec, (str, int)):
        raise InputError(f"task: expected a task number 1-{NUM_TASKS}, a task name or a "
                         f"path to a task file, got {spec!r}")
    s = str(spec).strip()
    if isinstance(spec, int) or (s.isdigit() and s.isascii()):
        n = int(s)
        if not 1 <= n <= NUM_TASKS:
            raise InputError(f"no task {printable(s, 40)}: tasks are numbered 1-{NUM_TASKS}")
        return tasks_dir() / f"task{n:02d}.toml"
    m = re.fullmatch(r"task0*(\d{1,3})", s, flags=re.ASCII)
    if m:
        n = int(m.group(1))
        path = tasks_dir() / f"task{n:02d}.toml"
        if not path.is_file():
            raise InputError(f"no task {s!r}: the tasks are task01 ... task{NUM_TASKS:02d}")
        return path
    if s.endswith(".toml") or "/" in s or _exists(s):
        return Path(s)
    raise InputError(f"no task {printable(s, 80)!r}: give a number 1-{NUM_TASKS}, a task name "
                     f"(task01 ... task{NUM_TASKS:02d}) or a path to a task file")


def _exists(s: str) -> bool:
    try:
        return Path(s).exists()
    except (OSError, ValueError):
        return False


def task_files(specs, option: str = "TASK") -> dict[str, Path]:
    """The task files of several task specs, keyed as messages name them (``--tasks
    3``, ``--tasks my.toml``): the inputs of a command for :mod:`lead1.outputs`."""
    return {f"{option} {s}": task_file(s) for s in specs}


def load_task_file(path) -> Task:
    """Read, parse and validate one task file."""
    path = Path(path)
    return parse_task(read_text(path, "task"), path)


def parse_task(text: str, path="<task>") -> Task:
    """Parse and validate the text of a task file; ``path`` names it in messages."""
    return _Validator(path).task(parse_toml(text, path, "task"))


# -- validation -------------------------------------------------------------------------
_MISSING = object()


def _fmt_pos(p) -> str:
    return f"[{p[0]}, {p[1]}]"


class _Validator:
    def __init__(self, path):
        self.path = Path(path) if not isinstance(path, Path) else path

    def fail(self, field: str, msg: str):
        raise InputError(f"{where(self.path, field=field)}: {msg}")

    # typed getters ------------------------------------------------------------------
    def table(self, data: dict, key: str, field: str, allowed: tuple[str, ...]) -> dict:
        v = data.get(key, _MISSING)
        if v is _MISSING:
            self.fail(field, f"missing (a [{field}] table is required)")
        if not isinstance(v, dict):
            self.fail(field, f"must be a table [{field}], not {_type(v)}")
        self.no_unknown(v, field, allowed)
        return v

    def no_unknown(self, data: dict, prefix: str | None, allowed: tuple[str, ...]):
        for k in data:
            if k not in allowed:
                f = f"{prefix}.{k}" if prefix else k
                self.fail(f, f"unknown field (expected one of: {', '.join(allowed)})")

    def get(self, data, key, field, typ, default=_MISSING, required_because=""):
        v = data.get(key, _MISSING)
        if v is _MISSING:
            if default is not _MISSING:
                return default
            self.fail(field, "missing" + (f" ({required_because})" if required_because else ""))
        ok = {
            "str": isinstance(v, str),
            "int": isinstance(v, int) and not isinstance(v, bool),
            "number": isinstance(v, (int, float)) and not isinstance(v, bool),
        }[typ]
        if not ok:
            want = {"str": "a string", "int": "an integer", "number": "a number"}[typ]
            self.fail(field, f"must be {want}, not {_type(v)} {v!r}")
        return v

    def choice(self, data, key, field, choices, default=_MISSING):
        v = self.get(data, key, field, "str", default)
        if v not in choices:
            self.fail(field, f"unknown value {v!r} (expected one of: {', '.join(choices)})")
        return v

    def pair(self, data, key, field, what, required_because=""):
        v = data.get(key, _MISSING)
        if v is _MISSING:
            self.fail(field, "missing" + (f" ({required_because})" if required_because else ""))
        if (not isinstance(v, list) or len(v) != 2
                or not all(isinstance(x, int) and not isinstance(x, bool) for x in v)):
            self.fail(field, f"must be {what}, two integers like [1, 2], not {v!r}")
        return (v[0], v[1])

    def forbid(self, data, key, field, why):
        if key in data:
            self.fail(field, f"not allowed here: {why}")

    # the task -------------------------------------------------------------------------
    def task(self, data: dict) -> Task:
        self.no_unknown(data, None, ("name", "epochs", "step_cap", "world", "start", "goal"))
        name = self.get(data, "name", "name", "str")
        if not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
            self.fail("name", f"{name!r} must be letters, digits, '_', '.' or '-'")
        epochs = self.get(data, "epochs", "epochs", "int")
        if epochs < 1:
            self.fail("epochs", f"must be at least 1, not {epochs}")
        step_cap = self.get(data, "step_cap", "step_cap", "int", DEFAULT_STEP_CAP)
        if step_cap < 1:
            self.fail("step_cap", f"must be at least 1, not {step_cap}")
        world = self.world(self.table(data, "world", "world", (
            "kind", "size", "layout", "obstacle_fraction", "topology", "view")))
        start = self.start(self.table(data, "start", "start", ("mode", "position")), world)
        goal = self.goal(self.table(data, "goal", "goal", (
            "mode", "position", "predicate", "label", "given_by")), world)
        if world.kind == "fixed":
            self.solvable(world, start, goal)
        return Task(name, epochs, step_cap, world, start, goal, self.path)

    def world(self, d: dict) -> WorldSpec:
        kind = self.choice(d, "kind", "world.kind", WORLD_KINDS)
        h, w = self.pair(d, "size", "world.size", "[rows, columns]")
        if not (1 <= h <= MAX_SIZE and 1 <= w <= MAX_SIZE) or h * w < 2:
            self.fail("world.size", f"[{h}, {w}]: rows and columns must be 1-{MAX_SIZE}, "
                                    f"with at least 2 cells")
        topology = self.choice(d, "topology", "world.topology", TOPOLOGIES, "torus")
        view = self.choice(d, "view", "world.view", VIEWS, "egocentric")
        layout = fraction = None
        if kind == "fixed":
            self.forbid(d, "obstacle_fraction", "world.obstacle_fraction",
                        "a fixed world has a layout")
            text = self.get(d, "layout", "world.layout", "str",
                            required_because="a fixed world needs a layout")
            layout = self.layout(text, h, w)
            wd = World(layout, topology, view)
            if not wd.passable_cells():
                self.fail("world.layout", "no passable cell")
            amb = wd.ambiguous_cells()
            if amb:
                a, b = amb[0]
                self.fail("world.layout",
                          f"cells {_fmt_pos(a)} and {_fmt_pos(b)} show the same percept "
                          f"(the layout repeats under a shift): the agent could not tell "
                          f"them apart")
        else:
            self.forbid(d, "layout", "world.layout",
                        "a variable world gets a new random layout every epoch")
            fraction = float(self.get(d, "obstacle_fraction", "world.obstacle_fraction",
                                      "number", DEFAULT_OBSTACLE_FRACTION))
            if not 0.0 <= fraction < 1.0:
                self.fail("world.obstacle_fraction", f"{fraction} must be in [0, 1)")
            if h * w - int(round(fraction * h * w)) < 2:
                self.fail("world.obstacle_fraction",
                          f"{fraction} leaves fewer than 2 passable cells in {h}x{w}")
        return WorldSpec(kind, (h, w), layout, fraction, topology, view)

    def layout(self, text: str, h: int, w: int) -> Layout:
        lines = [ln for ln in text.strip("\n").splitlines() if ln.strip()]
        rows = []
        for i, line in enumerate(lines, 1):
            row = []
            for tok in line.split():
                if len(tok) > 1 and all(ch in LABEL_TO_CHAR.values() for ch in tok):
                    self.fail("world.layout", f"row {i}: {tok!r} is not one character "
                                              f"(write the characters blank-separated)")
                try:
                    row.extend(parse_layout(tok)[0])
                except ValueError:
                    chars = " ".join(c for c in LABEL_TO_CHAR.values() if c != "A")
                    self.fail("world.layout", f"row {i}: unknown label character {tok!r} "
                                              f"(expected one of: {chars})")
            rows.append(tuple(row))
        if not rows:
            self.fail("world.layout", "empty")
        for i, row in enumerate(rows, 1):
            if len(row) != len(rows[0]):
                self.fail("world.layout", f"ragged rows: row {i} has {len(row)} cells, "
                                          f"row 1 has {len(rows[0])}")
        if (len(rows), len(rows[0])) != (h, w):
            self.fail("world.layout", f"size mismatch: the layout is {len(rows)}x"
                                      f"{len(rows[0])}, world.size says {h}x{w}")
        return tuple(rows)

    def position(self, d, field, world: WorldSpec, what) -> Pos:
        p = self.pair(d, "position", field, "[row, col]",
                      required_because=f"{what} mode 'fixed' needs a position")
        h, w = world.size
        if not (0 <= p[0] < h and 0 <= p[1] < w):
            self.fail(field, f"{_fmt_pos(p)} is outside the {h}x{w} world "
                             f"(rows 0-{h - 1}, columns 0-{w - 1})")
        label = world.layout[p[0]][p[1]]
        if label in OBSTACLES:
            self.fail(field, f"{_fmt_pos(p)} is on an obstacle ({label}): the {what} must "
                             f"be a passable cell")
        return p

    def start(self, d: dict, world: WorldSpec) -> StartSpec:
        mode = self.choice(d, "mode", "start.mode", START_MODES)
        if mode == "random":
            self.forbid(d, "position", "start.position", "only with start mode 'fixed'")
            return StartSpec(mode, None)
        if world.kind == "variable":
            self.fail("start.mode", "a variable world needs start mode 'random' (its "
                                    "layout is new every epoch)")
        return StartSpec(mode, self.position(d, "start.position", world, "start"))

    def goal(self, d: dict, world: WorldSpec) -> GoalSpec:
        mode = self.choice(d, "mode", "goal.mode", GOAL_MODES)
        given_by = self.choice(d, "given_by", "goal.given_by", GIVEN_BY)
        position = predicate = label = None
        if mode != "fixed":
            self.forbid(d, "position", "goal.position", "only with goal mode 'fixed'")
        if mode != "predicate":
            self.forbid(d, "predicate", "goal.predicate", "only with goal mode 'predicate'")
            self.forbid(d, "label", "goal.label", "only with goal mode 'predicate'")
        if mode == "fixed":
            if world.kind == "variable":
                self.fail("goal.mode", "a variable world needs goal mode 'random' or "
                                       "'predicate' (its layout is new every epoch)")
            position = self.position(d, "goal.position", world, "goal")
        elif mode == "predicate":
            why = "goal mode 'predicate' needs it"
            predicate = self.choice(d, "predicate", "goal.predicate", PREDICATES)
            label = self.get(d, "label", "goal.label", "str", required_because=why)
            if label not in LAYOUT_LABELS:
                self.fail("goal.label", f"unknown label {label!r} (expected one of: "
                                        f"{', '.join(sorted(LAYOUT_LABELS))})")
            if given_by == "injection":
                self.fail("goal.given_by", "a predicate goal has many goal states, no one "
                                           "goal percept to inject: use 'reinforcement'")
            if world.kind == "variable":
                if label == "wall" and world.topology == "torus":
                    self.fail("goal.label", "a torus world has no wall")
                if (label in OBSTACLES and label != "wall"
                        and int(round(world.obstacle_fraction * world.size[0]
                                      * world.size[1])) == 0):
                    self.fail("goal.label", f"obstacle_fraction {world.obstacle_fraction} "
                                            f"gives no obstacle, so never a {label}")
        return GoalSpec(mode, position, predicate, label, given_by)

    def solvable(self, ws: WorldSpec, start: StartSpec, goal: GoalSpec):
        world = World(ws.layout, ws.topology, ws.view)
        problem = world.unsolvable(start.position if start.mode == "fixed" else None,
                                   goal.position if goal.mode == "fixed" else None,
                                   goal.label if goal.mode == "predicate" else None)
        if problem is not None:
            part, why = problem
            self.fail("start.position" if part == "start" else
                      {"predicate": "goal.label", "fixed": "goal.position",
                       "random": "goal.mode"}[goal.mode], why)


def _type(v) -> str:
    return {bool: "a boolean", int: "an integer", float: "a number", str: "a string",
            list: "an array", dict: "a table"}.get(type(v), type(v).__name__)
