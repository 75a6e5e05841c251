"""The README's and docs/' examples are tests: every command they quote runs, in a fresh
process, in a temporary directory, and the lines they quote as its output are in what it
prints (numbers included; only durations, which no run repeats, are masked).

What counts as a quoted example (:func:`examples`):
- in a code block, a line ``$ COMMAND`` (a trailing ``\\`` continues it), with the lines
  after it, up to the next ``$`` line or the block's end, as its quoted output (in order;
  an excerpt may leave lines out, never change one);
- a ``python`` code block: run as a script, in order with the commands around it;
- a table row ``| `lead1 ...` | `lead1: error: ...` |``: the command and its one-line
  error (a trailing ``...`` quotes a prefix);
- in a code block with no ``$`` line, a line that is a ``lead1`` or ``bash scripts/``
  command (a usage line: its output is not quoted, so it must exit 0);
- the README's set-up transcript, whose command is on its ``running LEAD1`` line, and the
  ``--record`` command it names in prose (run at a small epoch count).

The commands of one document run in order in one directory, so that a later one reads
what an earlier one wrote, as a reader following the page would. A few commands cannot
run inside the suite (they build whole Debian roots or run for many minutes): they are
listed in :data:`NOT_RUN` with the reason; usage lines that run for minutes, or hold
placeholders (``DIR``, ``adp|qlearning``, ``[--trace T.jsonl]``), run as the variants of
:data:`VARIANTS`, at tiny budgets (as CleanRL's tests run its scripts). Tests keep both
lists to commands the documents still quote.
"""
from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

#: commands quoted in the documents that the suite does not run, and why
NOT_RUN = {
    "bash scripts/setup": "the install itself: .ci/run runs it in a clean clone before the suite",
    "bash scripts/test": "the suite itself (.ci/run runs it)",
    "sudo bash scripts/fresh-debian 13":
        "builds a Debian 13 root with debootstrap and runs set-up and the suite in it "
        "(minutes, root, the network); tests/test_setup_preflight.py covers its checks",
    "sudo bash scripts/fresh-debian 12":
        "as for Debian 13, with a build of SWI-Prolog (several minutes)",
}

#: usage lines that run for minutes or hold placeholders -> the commands the suite runs
VARIANTS = {
    "lead1 run --env MiniGrid-DoorKey-8x8-v0 --agent lead1 --param search=relative "
    "--param explore=local --param plan_unknown=keep --param try_unknown=0.2 "
    "--param node_cap=8192": [
        "lead1 run --env MiniGrid-DoorKey-8x8-v0 --agent lead1 --param search=relative "
        "--param explore=local --param plan_unknown=keep --param try_unknown=0.2 "
        "--param node_cap=8192 --epochs 2"],
    "lead1 reproduce --trials 5 --jobs 2 --out runs/paper": [
        "lead1 reproduce --trials 1 --jobs 2 --tasks 1,9 --epochs 3 --out runs/paper"],
    "lead1 run 10 --record DIR --record-epochs 0,10,last": [
        "lead1 run 10 --epochs 11 --record gifs --record-epochs 0,10,last"],
    "lead1 run 8 --agent ppo --param train_steps=50000": [
        "lead1 run 8 --agent ppo --param train_steps=64 --epochs 2"],
    "lead1 run 8 --agent dqn": ["lead1 run 8 --agent dqn --param train_steps=64 --epochs 2"],
    "lead1 run --env MiniGrid-DoorKey-5x5-v0 --agent lead1 --search shallowest "
    "--param explore=novelty --epochs 60 --seed 0 [--trace T.jsonl] [--model-out M.pl]": [
        "lead1 run --env MiniGrid-DoorKey-5x5-v0 --agent lead1 --search shallowest "
        "--param explore=novelty --epochs 2 --seed 0 --trace T.jsonl --model-out M.pl"],
    "lead1 run --env MiniGrid-LavaGapS5-v0 --agent adp|qlearning --epochs 60": [
        "lead1 run --env MiniGrid-LavaGapS5-v0 --agent adp --epochs 3",
        "lead1 run --env MiniGrid-LavaGapS5-v0 --agent qlearning --epochs 3"],
    "lead1 run --env MiniGrid-DoorKey-5x5-v0 --agent lead1 --param search=relative "
    "--param explore=novelty --param plan_unknown=keep --param try_unknown=0.2": [
        "lead1 run --env MiniGrid-DoorKey-5x5-v0 --agent lead1 --param search=relative "
        "--param explore=novelty --param plan_unknown=keep --param try_unknown=0.2 "
        "--epochs 2"],
}

#: a duration: no two runs print the same one
_DURATION = re.compile(r"\b\d+(?:\.\d+)? ?s\b")


@dataclass
class Example:
    """One quoted command (or Python script) and the lines quoted as its output."""

    doc: Path
    line: int                       # 1-based line of the command in the document
    command: str                    # a shell command, or a Python script's text
    expected: list[str] = field(default_factory=list)
    python: bool = False
    prefix: bool = False            # the last expected line is quoted as a prefix ("...")
    setup_transcript: bool = False  # the README's set-up lines: only LEAD1's part is checked

    @property
    def where(self) -> str:
        return f"{self.doc.relative_to(ROOT)}:{self.line}"


def _blocks(lines: list[str]):
    """The code blocks of a Markdown page: (first line number, language, lines), with a
    fenced block's fence and an indented block's indent removed."""
    i = 0
    prev_blank = True
    while i < len(lines):
        line = lines[i]
        if line.startswith("```"):
            lang, start, body = line[3:].strip(), i + 2, []
            i += 1
            while i < len(lines) and not lines[i].startswith("```"):
                body.append(lines[i])
                i += 1
            yield start, lang, body
            i += 1
            prev_blank = False
            continue
        if prev_blank and line.startswith("    ") and line.strip():
            start, body = i + 1, []
            while i < len(lines) and (lines[i].startswith("    ") or not lines[i].strip()):
                body.append(lines[i][4:])
                i += 1
            while body and not body[-1].strip():
                body.pop()
            yield start, "", body
            prev_blank = False
            continue
        prev_blank = not line.strip()
        i += 1


_TABLE_ERROR = re.compile(r"^\| `(lead1 [^`]+)` \| `+\s*(lead1: error: .+?)\s*`+ \|")


def examples(doc: Path) -> list[Example]:
    """Every quoted example of ``doc``, in the page's order."""
    lines = doc.read_text(encoding="utf-8").splitlines()
    found: list[Example] = []
    for start, lang, body in _blocks(lines):
        if lang == "python":
            found.append(Example(doc, start, "\n".join(body) + "\n", python=True))
            continue
        if body and body[0].startswith("[setup]"):
            run = next((b for b in body if "running LEAD1" in b), None)
            if run is not None:
                cmd = run.split(": ", 1)[1].strip()
                out = [b for b in body if b.strip() and not b.startswith("[setup]")]
                found.append(Example(doc, start, cmd, out, setup_transcript=True))
            continue
        if not any(b.startswith("$ ") for b in body):
            found.extend(_usage_lines(doc, start, body))
            continue
        current = None
        j = 0
        while j < len(body):
            text = body[j]
            if text.startswith("$ "):
                cmd, k = text[2:], j
                while cmd.endswith("\\") and k + 1 < len(body):
                    k += 1
                    cmd = cmd[:-1].rstrip() + " " + body[k].strip()
                current = Example(doc, start + j, cmd.strip())
                found.append(current)
                j = k + 1
                continue
            if current is not None and text.strip():
                current.expected.append(text)
            j += 1
    for n, line in enumerate(lines, 1):
        m = _TABLE_ERROR.match(line)
        if m:
            msg = m.group(2)
            prefix = msg.endswith("...")
            found.append(Example(doc, n, m.group(1), [msg[:-3].rstrip() if prefix else msg],
                                 prefix=prefix))
    return found


_USAGE = re.compile(r"^(lead1 (tasks|show|run|reproduce|sweep|plot|learn|predict|rules|bnet)\b|"
                    r"bash scripts/)")


def _usage_lines(doc: Path, start: int, body: list[str]) -> list[Example]:
    """The commands of a block that quotes no output: each must exit 0."""
    found, j = [], 0
    while j < len(body):
        text = body[j].strip()
        if _USAGE.match(text):
            cmd, k = text, j
            while cmd.endswith("\\") and k + 1 < len(body):
                k += 1
                cmd = cmd[:-1].rstrip() + " " + body[k].strip()
            cmd = re.sub(r"\s+#.*$", "", cmd).strip()
            found.append(Example(doc, start + j, cmd))
            j = k + 1
        else:
            j += 1
    return found


def normal(line: str) -> str:
    """A line as compared: surrounding blanks stripped, inner runs of blanks as one,
    durations masked."""
    return _DURATION.sub("<duration>", " ".join(line.split()))


def missing(expected: list[str], actual: str, prefix: bool = False) -> list[str]:
    """The quoted lines that are not, in the quoted order, lines of ``actual``."""
    have = [normal(x) for x in actual.splitlines()]
    at, lost = 0, []
    for k, want in enumerate(expected):
        w = normal(want)
        last = prefix and k == len(expected) - 1
        hit = next((i for i in range(at, len(have))
                    if (have[i].startswith(w) if last else have[i] == w)), None)
        if hit is None:
            lost.append(want)
        else:
            at = hit + 1
    return lost


def _env() -> dict:
    env = dict(os.environ)
    bindir = str(Path(sys.prefix) / "bin")
    env["PATH"] = bindir + os.pathsep + env.get("PATH", "")
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    env.setdefault("COLUMNS", "100")
    env["PYTHONUNBUFFERED"] = "1"       # stdout and stderr interleaved as written
    return env


def run_example(ex: Example, cwd: Path) -> subprocess.CompletedProcess:
    """Run ``ex`` in ``cwd`` in a fresh process (a Python script as ``python``); its
    stderr joins its stdout, in the order written, as a terminal shows them."""
    if ex.python:
        script = cwd / f"example_{ex.line}.py"
        script.write_text(ex.command, encoding="utf-8")
        argv = [sys.executable, str(script)]
    else:
        argv = shlex.split(ex.command)
    return subprocess.run(argv, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          text=True, env=_env(), timeout=900, stdin=subprocess.DEVNULL)


def _runnable(doc: Path) -> list[Example]:
    """The examples the suite runs, in order: those of :data:`NOT_RUN` left out, those of
    :data:`VARIANTS` replaced by their tiny-budget commands."""
    out = []
    for e in examples(doc):
        if e.python:
            out.append(e)
        elif e.command in VARIANTS:
            out.extend(Example(e.doc, e.line, v) for v in VARIANTS[e.command])
        elif e.command not in NOT_RUN:
            out.append(e)
    return out


@pytest.fixture(scope="module")
def transcripts(tmp_path_factory):
    """Every document's examples run in order, the README first, all in one directory
    (docs/ continue from the README's files, as the pages say): {doc: [(example,
    completed process)]}. Run once; the tests below read it."""
    out = {}
    cwd = tmp_path_factory.mktemp("docs")
    for doc in DOCUMENTS:
        exs = _runnable(doc)
        if exs:
            out[doc] = [(e, run_example(e, cwd)) for e in exs]
    return out


def test_the_documents_quote_examples():
    """The parser finds the README's walk-through (catching a change of its form)."""
    readme = examples(ROOT / "README.md")
    commands = [e.command for e in readme]
    assert any(e.python for e in readme)
    for want in ("lead1 learn train.jsonl --out walks.pl --search shallowest",
                 "lead1 predict walks.pl test.jsonl --out pred.jsonl",
                 "lead1 rules show walks.pl --action right", "lead1 run 1 --agent lead1"):
        assert want in commands, commands
    assert any(c.startswith("lead1 rules diff") for c in commands)
    assert any("MiniGrid" in c for c in commands)


@pytest.mark.slow
def test_every_quoted_command_prints_what_the_page_quotes(transcripts):
    problems = []
    for doc, runs in transcripts.items():
        for ex, proc in runs:
            said = proc.stdout
            errs = ex.expected and normal(ex.expected[-1]).startswith("lead1: error:")
            if proc.returncode != 0 and not errs:
                problems.append(f"{ex.where}: `{ex.command[:80]}` exited {proc.returncode}:\n"
                                f"{said[-2000:]}")
                continue
            lost = missing(ex.expected, said, ex.prefix)
            if lost:
                problems.append(f"{ex.where}: `{ex.command[:80]}` did not print:\n  "
                                + "\n  ".join(lost) + f"\nit printed:\n{said[-3000:]}")
    assert not problems, "\n\n".join(problems)


@pytest.mark.slow
def test_altering_a_quoted_figure_fails(transcripts):
    """The comparison sees a changed number: each README example that quotes a figure,
    with one digit of it changed, no longer matches what the command printed."""
    checked = 0
    for ex, proc in transcripts[ROOT / "README.md"]:
        said = proc.stdout
        for k, line in enumerate(ex.expected):
            m = re.search(r"\d", _DURATION.sub("", line))
            if not m:
                continue
            pos = line.index(_DURATION.sub("", line)[m.start():][:1], 0)
            digit = line[pos]
            altered = line[:pos] + ("1" if digit != "1" else "2") + line[pos + 1:]
            changed = ex.expected[:k] + [altered] + ex.expected[k + 1:]
            assert not missing(ex.expected, said, ex.prefix), ex.where
            assert missing(changed, said, ex.prefix), (ex.where, altered)
            checked += 1
            break
    assert checked >= 5


def test_the_record_command_the_readme_names_makes_gifs(tmp_path):
    """The README's GIF command (at a small epoch count: the picture is of epoch 62)."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    m = re.search(r"`(lead1 run 10 --epochs (\d+) --record DIR --record-epochs (\d+))`", text)
    assert m, "the README names its --record command"
    cmd = m.group(1).replace(f"--epochs {m.group(2)}", "--epochs 3") \
        .replace(f"--record-epochs {m.group(3)}", "--record-epochs 2")
    proc = run_example(Example(ROOT / "README.md", 0, cmd.replace("DIR", "gifs")), tmp_path)
    assert proc.returncode == 0, proc.stdout
    gifs = sorted(p.name for p in (tmp_path / "gifs").iterdir())
    assert gifs == ["task10-lead1-trial0-epoch002.gif"]
    assert (tmp_path / "gifs" / gifs[0]).read_bytes()[:6] in (b"GIF87a", b"GIF89a")


def test_commands_not_run_or_run_smaller_are_still_quoted():
    quoted = {e.command for doc in DOCUMENTS for e in examples(doc)}
    assert set(NOT_RUN) <= quoted, set(NOT_RUN) - quoted
    assert set(VARIANTS) <= quoted, set(VARIANTS) - quoted


def test_the_comparison_reads_excerpts_in_order():
    out = "a 1\nb  2\nc 0.5 s\nd\n"
    assert missing(["a 1", "c 9.1 s"], out) == []          # durations masked, lines skipped
    assert missing(["c 0.5 s", "a 1"], out) == ["a 1"]      # order matters
    assert missing(["b 3"], out) == ["b 3"]                 # a figure is compared
    assert missing(["lead1: error: x"], "lead1: error: x y z\n", prefix=True) == []
