"""Results files: the row schema, reading, writing, resuming, and the verdict.

A results file is JSON Lines, one row per epoch (file format: ``docs/formats.md``)::

    {"task": "task01", "agent": "adp", "trial": 0, "seed": 0, "epoch": 0,
     "actions": 7, "optimal": 2, "reached": true}

``task``: the task's name; ``agent``: the row set (``lead1``, ``lead1-shallowest``, ``adp``,
``qlearning``, or any registered agent); ``trial`` and ``seed``: the trial's number and its
seed; ``epoch``: from 0; ``actions``: the actions taken in the epoch; ``optimal``: the
epoch's shortest path length, or ``null`` where it is not known (an external environment);
``reached``: the goal was reached. Optional last fields, each present only when set:
``env`` names the Gymnasium environment a run was made in (runs made with ``--env``);
``train_steps``, a deep-RL agent's environment steps trained on by the end of the epoch
(``--agent ppo|dqn``); ``params``, the agent parameters of a ``lead1 sweep`` setting (an
object of name -> number, string or boolean, keys sorted); ``optimal_note``, why
``optimal`` is null where the env's search could not tell (a MiniGrid search that stopped
at its state cap: ``lead1/envs/optimal.py``). The fields are
written in this order, so the same rows give the same bytes.

A trial is identified by ``(task, agent, trial, seed)`` (:func:`trial_key`) and is finished
when its rows hold exactly the epochs ``0..N-1``.

The verdict (``docs/reconstruction.md#tasks-and-verdicts``): the last :data:`LAST_EPOCHS`
epochs of every trial of a (task, agent) are pooled; the agent *solved* the task when their
actions sum to at most :data:`SOLVED_RATIO` times their optimal lengths. Without optimal
lengths (``optimal`` null) the verdict is not defined: the summaries then report the
success rate and the mean actions only.

``lead1 run``'s summary, ``lead1 reproduce``'s ``table.md`` and ``lead1 plot`` all take
their numbers and verdicts from :func:`summarize` and :func:`summarize_trials` here.
"""
from __future__ import annotations

import contextlib
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

from lead1.errors import InputError, OutputError, json_reason, where

#: The fields of every results row, in file order.
FIELDS: tuple[str, ...] = (
    "task", "agent", "trial", "seed", "epoch", "actions", "optimal", "reached")
#: Fields a row may carry after :data:`FIELDS`, in file order, each only when it is set.
OPTIONAL_FIELDS: tuple[str, ...] = ("env", "train_steps", "params", "optimal_note")
#: How many final epochs of each trial the verdict pools.
LAST_EPOCHS = 50
#: Solved: pooled actions of the last epochs at most this many times their optimal sum.
SOLVED_RATIO = 1.5

TrialKey = tuple[str, str, int, int]


def make_row(task: str, agent: str, trial: int, seed: int, epoch: int, actions: int,
             optimal: int | None, reached: bool, env: str | None = None) -> dict:
    """One results row, its fields in file order (``env`` only when given)."""
    row = {"task": task, "agent": agent, "trial": trial, "seed": seed, "epoch": epoch,
           "actions": actions, "optimal": optimal, "reached": reached}
    if env is not None:
        row["env"] = env
    return row


def trial_key(row: dict) -> TrialKey:
    """``(task, agent, trial, seed)``: which trial a row belongs to."""
    return (row["task"], row["agent"], row["trial"], row["seed"])


def row_line(row: dict) -> str:
    """The JSON line (with its newline) of ``row``: :data:`FIELDS` in order, then the
    optional fields it sets."""
    try:
        out = {k: row[k] for k in FIELDS}
    except KeyError as e:
        raise InputError(f"results row without field {e.args[0]!r}: {row!r}") from None
    for k in OPTIONAL_FIELDS:
        if row.get(k) is not None:
            out[k] = dict(sorted(row[k].items())) if k == "params" else row[k]
    return json.dumps(out) + "\n"


# --- reading --------------------------------------------------------------------------

def _is_count(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v >= 0


def check_row(obj, path, line: int) -> dict:
    """``obj`` (a parsed JSON line) as a results row, fields in file order; else one
    :class:`InputError` naming the file, the line and the field."""
    if not isinstance(obj, dict):
        raise InputError(f"{where(path, line)}: expected a JSON object, got "
                         f"{type(obj).__name__}")
    for key in FIELDS:
        if key not in obj:
            raise InputError(f"{where(path, line, key)}: missing")
    for key in obj:
        if key not in FIELDS and key not in OPTIONAL_FIELDS:
            raise InputError(f"{where(path, line, key)}: not a results field (fields: "
                             f"{', '.join(FIELDS + OPTIONAL_FIELDS)})")
    for key in ("task", "agent"):
        if not isinstance(obj[key], str):
            raise InputError(f"{where(path, line, key)}: expected a string, got {obj[key]!r}")
    seed = obj["seed"]
    if isinstance(seed, bool) or not isinstance(seed, int):
        raise InputError(f"{where(path, line, 'seed')}: expected an integer, got {seed!r}")
    for key in ("trial", "epoch", "actions"):
        if not _is_count(obj[key]):
            raise InputError(f"{where(path, line, key)}: expected an integer >= 0, "
                             f"got {obj[key]!r}")
    if obj["optimal"] is not None and not _is_count(obj["optimal"]):
        raise InputError(f"{where(path, line, 'optimal')}: expected an integer >= 0 or null, "
                         f"got {obj['optimal']!r}")
    if not isinstance(obj["reached"], bool):
        raise InputError(f"{where(path, line, 'reached')}: expected true or false, "
                         f"got {obj['reached']!r}")
    if "env" in obj and not (isinstance(obj["env"], str) and obj["env"]):
        raise InputError(f"{where(path, line, 'env')}: expected an environment id (a "
                         f"non-empty string), got {obj['env']!r}")
    if "params" in obj and not (isinstance(obj["params"], dict) and all(
            isinstance(v, (int, float, str, bool)) for v in obj["params"].values())):
        raise InputError(f"{where(path, line, 'params')}: expected an object of parameter "
                         f"values (numbers, strings, booleans), got {obj['params']!r}")
    if "optimal_note" in obj and not (isinstance(obj["optimal_note"], str)
                                      and obj["optimal"] is None):
        raise InputError(f"{where(path, line, 'optimal_note')}: expected a string saying "
                         f"why optimal is null (only with optimal null), got "
                         f"{obj['optimal_note']!r}")
    if "train_steps" in obj and not _is_count(obj["train_steps"]):
        raise InputError(f"{where(path, line, 'train_steps')}: expected an integer >= 0 "
                         f"(a deep-RL agent's steps trained on), got {obj['train_steps']!r}")
    return {k: obj[k] for k in FIELDS + OPTIONAL_FIELDS if k in obj}


@dataclass
class Parsed:
    """A results file read line by line: the rows of its whole lines, where each row's line
    starts and ends (byte offsets), and whether a last line without its newline was left
    out (``cut``: a write cut short by a kill)."""

    rows: list[dict]
    spans: list[tuple[int, int]]
    cut: bool
    data: bytes


def parse_results(path) -> Parsed:
    """Read the results file ``path``. Every whole line (blank lines aside) must be a row;
    a last line without its newline is left out and reported as ``cut``. A missing file,
    a line that is not JSON or not a row: one :class:`InputError` naming file and line."""
    from lead1.inputs import read_bytes

    p = Path(path)
    data = read_bytes(p, "results")   # bounded, regular files only
    end = data.rfind(b"\n") + 1  # 0 when there is no whole line at all
    rows, spans, start = [], [], 0
    for n, raw in enumerate(data[:end].split(b"\n")[:-1], start=1):
        span = (start, start + len(raw) + 1)
        start = span[1]
        if not raw.strip():
            continue
        rows.append(_parse_line(raw, p, n))
        spans.append(span)
    return Parsed(rows, spans, end < len(data), data)


def _parse_line(raw: bytes, path, n: int) -> dict:
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise InputError(f"{where(path, n)}: not UTF-8 text") from None
    try:
        obj = json.loads(text)
    except json.JSONDecodeError as e:
        raise InputError(f"{where(path, n)}: not a JSON line ({json_reason(e)})") from None
    except RecursionError:
        raise InputError(f"{where(path, n)}: not a results row (JSON nested too deeply)") from None
    except ValueError:      # an integer of more than 4,300 digits
        raise InputError(f"{where(path, n)}: not a JSON line (an integer too long to "
                         f"read)") from None
    return check_row(obj, path, n)


def read_results(path) -> list[dict]:
    """The rows of the results file ``path``, strictly: every line must be a row (a last
    line without its newline too). See :func:`parse_results` for the errors."""
    parsed = parse_results(path)
    if parsed.cut:
        data = parsed.data
        tail = data[data.rfind(b"\n") + 1:]
        if tail.strip():
            parsed.rows.append(_parse_line(tail, Path(path), data.count(b"\n") + 1))
    return parsed.rows


# --- writing and resuming -------------------------------------------------------------

class _Discarded(Exception):
    """Thrown into whole_path to make it drop its temporary file."""


class ResultsWriter:
    """Writes results rows, whole lines, each :meth:`write` flushed (``sync``: and synced
    to disk, so a kill or a power cut leaves only whole lines behind).

    ``mode`` "w" (default) writes a new file whole or not at all
    (:func:`lead1.outputs.whole_path`): the rows go to a temporary file beside ``path``,
    renamed over it when the writer is closed without an error, so a failed run leaves an
    earlier file as it was. "a" appends to ``path`` itself (a resumable file). Use it as a
    context manager, or call :meth:`close`. A write error is one OutputError line. The
    writer is callable, so it can be ``run_trial``'s ``on_epoch``.
    """

    def __init__(self, path, mode: str = "w", sync: bool = False):
        from lead1.outputs import whole_path

        if mode not in ("w", "a"):
            raise ValueError(f"mode must be 'w' or 'a', got {mode!r}")
        self.path = Path(path)
        self.sync = sync
        self._stack = contextlib.ExitStack()
        target = self.path
        if mode == "w":
            target = self._stack.enter_context(whole_path(self.path, "results file"))
        try:
            self._fh = open(target, mode, encoding="utf-8")
        except OSError as e:
            self._stack.close()
            raise OutputError(f"{self.path}: cannot write results file: {e.strerror}") from None

    def write(self, *rows: dict) -> None:
        """Append ``rows`` in one write (a whole trial, for resumable files)."""
        try:
            self._fh.write("".join(row_line(r) for r in rows))
            self._fh.flush()
            if self.sync:
                os.fsync(self._fh.fileno())
        except OSError as e:
            raise OutputError(f"{self.path}: cannot write results file: {e.strerror}") from None

    __call__ = write

    def close(self) -> None:
        """Close the file; in mode "w", the rows written replace ``path``."""
        try:
            self._fh.close()
        except OSError as e:
            self.discard()
            raise OutputError(f"{self.path}: cannot write results file: {e.strerror}") from None
        self._stack.close()

    def discard(self) -> None:
        """Close the file; in mode "w", ``path`` stays as it was."""
        try:
            self._fh.close()
        except OSError:
            pass
        gone = _Discarded()
        self._stack.__exit__(type(gone), gone, None)   # whole_path removes its temporary

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if exc[0] is None:
            self.close()
        else:
            self.discard()


def write_results(path, rows, mode: str = "w") -> None:
    """Write ``rows`` to the results file ``path``."""
    with ResultsWriter(path, mode) as w:
        w.write(*rows)


@dataclass
class Resumed:
    """What :func:`resume` found and did."""

    finished: set           # trial keys of finished trials, kept
    dropped_rows: int       # rows of unfinished trials removed
    cut_line: bool          # a cut last line removed


def resume(path, planned: dict[tuple, int], key=trial_key) -> Resumed:
    """Make the results file ``path`` safe to append to; its finished trials.

    ``planned`` maps the trials about to be run to the epochs each must have. A cut last
    line and the rows of every unfinished trial are removed: epochs missing or repeated,
    or fewer than planned. A planned trial with more epochs than planned is an error (the
    file holds another experiment). Rows of trials not planned are kept if their epochs
    are ``0..N-1`` for some N. ``key(row)`` names a row's trial (``lead1 sweep``: the
    trial key, then the setting's parameters). Finished rows are never rewritten: when
    everything removed follows them, the file is cut after them; otherwise their lines,
    byte for byte, go through a temporary file and a rename. A missing file is no trial.
    """
    path = Path(path)
    if not path.exists():
        return Resumed(set(), 0, False)
    parsed = parse_results(path)
    groups: dict[tuple, list[int]] = {}
    for r in parsed.rows:
        groups.setdefault(key(r), []).append(r["epoch"])
    finished = set()
    for k, epochs in groups.items():
        eps = sorted(epochs)
        if eps != list(range(len(eps))):
            continue  # epochs missing or duplicated: run again
        if k in planned and len(eps) < planned[k]:
            continue  # a trial cut short: run again
        if k in planned and len(eps) > planned[k]:
            raise InputError(
                f"{path}: {k[0]} {k[1]} trial {k[2]} (seed {k[3]}) has "
                f"{len(eps)} epochs there but this run asks for {planned[k]}: use another "
                f"--out directory (or the same --epochs)")
        finished.add(k)
    keep = [key(r) in finished for r in parsed.rows]
    dropped = keep.count(False)
    if dropped or parsed.cut:
        kept_spans = [s for s, k in zip(parsed.spans, keep) if k]
        last_kept = kept_spans[-1][1] if kept_spans else 0
        if all(s[0] >= last_kept for s, k in zip(parsed.spans, keep) if not k):
            with open(path, "r+b") as fh:
                fh.truncate(last_kept)
                fh.flush()
                os.fsync(fh.fileno())
        else:
            tmp = path.with_name(f".{path.name}.rewrite")
            with open(tmp, "wb") as fh:
                fh.write(b"".join(parsed.data[a:b] for a, b in kept_spans))
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, path)
    return Resumed(finished, dropped, parsed.cut)


# --- summaries and the verdict --------------------------------------------------------

@dataclass(frozen=True)
class TrialSummary:
    """One trial: all its epochs, and the statistics of its last epochs."""

    task: str
    agent: str
    trial: int
    seed: int
    epochs: int                     # all epochs of the trial
    reached: int                    # of them, those that reached the goal
    actions_mean: float             # mean actions of the last epochs
    optimal_mean: float | None      # mean optimal length of the same epochs (None: unknown)
    ratio: float | None             # their sum of actions / sum of optimal (None: unknown)
    success: float                  # fraction of the last epochs that reached the goal


@dataclass(frozen=True)
class Summary:
    """One (task, agent): its trials' last :data:`LAST_EPOCHS` epochs, pooled."""

    task: str
    agent: str
    trials: int
    epochs: int                     # pooled epochs
    actions_mean: float             # mean over trials of each trial's mean actions
    actions_spread: float           # sample standard deviation of those (0 for 1 trial)
    actions_pooled: float           # pooled actions per epoch
    optimal_mean: float | None      # mean optimal length of the same epochs, pooled
    ratio: float | None             # pooled sum of actions / pooled sum of optimal lengths
    success: float                  # fraction of the pooled epochs that reached the goal

    @property
    def solved(self) -> bool | None:
        """The verdict; None where it is not defined (epochs without an optimal length)."""
        return verdict(self.ratio)


def verdict(ratio: float | None) -> bool | None:
    """Solved (``ratio <= SOLVED_RATIO``); None when there is no ratio."""
    return None if ratio is None else ratio <= SOLVED_RATIO


@dataclass(frozen=True)
class Criterion:
    """When pooled last epochs count as solved: their ratio at most ``max_ratio`` and the
    fraction of them that reached the goal at least ``min_success``.

    The paper's (:data:`PAPER_CRITERION`) is the ratio alone: its tasks end an epoch
    only at the goal or the step cap, so an epoch that missed the goal shows in the
    ratio. Where an episode can end early without the goal (MiniGrid's lava, a wrong
    object picked up), a failure ends it in few actions and lowers the ratio, so such
    envs' adapters declare a success rate too (``verdict``, e.g. MiniGrid's: the
    suite benchmark's criterion).
    """

    max_ratio: float = SOLVED_RATIO
    min_success: float = 0.0

    def holds(self, ratio: float | None, success: float) -> bool | None:
        """Solved; None when there is no ratio."""
        if ratio is None:
            return None
        return ratio <= self.max_ratio and success >= self.min_success

    def describe(self) -> str:
        """The criterion in words, e.g. ``ratio <= 1.5``."""
        words = f"ratio <= {self.max_ratio:g}"
        if self.min_success > 0:
            words = f"success >= {self.min_success:.0%} and {words}"
        return words


#: The paper's verdict: the pooled ratio alone (docs/reconstruction.md#tasks-and-verdicts).
PAPER_CRITERION = Criterion()


def _trials(rows: Iterable[dict]) -> dict[tuple[str, str], dict[tuple[int, int], list[dict]]]:
    out: dict = {}
    for r in rows:
        out.setdefault((r["task"], r["agent"]), {}).setdefault(
            (r["trial"], r["seed"]), []).append(r)
    return out


def _ratio(actions: int, optimal: list) -> float | None:
    if any(o is None for o in optimal):
        return None
    total = sum(optimal)
    return actions / total if total else math.inf


def summarize_trials(rows: Iterable[dict], last: int = LAST_EPOCHS) -> list[TrialSummary]:
    """Per trial, in the order the rows first name them: see :class:`TrialSummary`
    (a trial of fewer than ``last`` epochs contributes all it has)."""
    out = []
    for (task, agent), trials in _trials(rows).items():
        for (trial, seed), rs in trials.items():
            tail = sorted(rs, key=lambda r: r["epoch"])[-last:]
            acts = sum(r["actions"] for r in tail)
            opt = [r["optimal"] for r in tail]
            ratio = _ratio(acts, opt)
            out.append(TrialSummary(
                task, agent, trial, seed, len(rs), sum(r["reached"] for r in rs),
                acts / len(tail), None if ratio is None else sum(opt) / len(tail), ratio,
                sum(r["reached"] for r in tail) / len(tail)))
    return out


def summarize(rows: Iterable[dict], last: int = LAST_EPOCHS) -> dict[tuple[str, str], Summary]:
    """Per (task, agent): the last ``last`` epochs of every trial, pooled (a trial of fewer
    epochs contributes all it has)."""
    return {(task, agent): pool(task, agent, [trials[k] for k in sorted(trials)], last)
            for (task, agent), trials in _trials(rows).items()}


def pool(task: str, agent: str, trials: Iterable[list[dict]],
         last: int = LAST_EPOCHS) -> Summary:
    """The :class:`Summary` of ``trials`` (each the rows of one trial), pooled as the
    verdict pools them: what :func:`summarize` gives each (task, agent), for callers that
    group trials otherwise (``lead1 sweep``: by setting)."""
    means, tot_a, opt, reached = [], 0, [], 0
    for rs in trials:
        tail = sorted(rs, key=lambda r: r["epoch"])[-last:]
        a = sum(r["actions"] for r in tail)
        means.append(a / len(tail))
        tot_a += a
        opt += [r["optimal"] for r in tail]
        reached += sum(r["reached"] for r in tail)
    m = sum(means) / len(means)
    sd = (math.sqrt(sum((x - m) ** 2 for x in means) / (len(means) - 1))
          if len(means) > 1 else 0.0)
    ratio = _ratio(tot_a, opt)
    return Summary(task, agent, len(means), len(opt), m, sd, tot_a / len(opt),
                   None if ratio is None else sum(opt) / len(opt), ratio, reached / len(opt))


def steps_to_streak(rows, n: int = 20) -> int | None:
    """Environment steps until the ``n``-th consecutive success (None if never): the
    benchmarks' "steps to 20 in a row". A deep-RL trainer's rows count its
    ``train_steps``, the steps of all its env copies."""
    total = streak = 0
    for r in rows:
        total = r["train_steps"] if "train_steps" in r else total + r["actions"]
        streak = streak + 1 if r["reached"] else 0
        if streak >= n:
            return total
    return None
