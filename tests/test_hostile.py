"""Hostile inputs and faults, each as it was first reported, now refused or handled.

Every case checks what a user sees: one ``lead1: error:`` line and a non-zero exit where
it is an error, no traceback, no crash, and no file changed that the command was not
asked to write (contents and modes, before and after). Most run in-process through
click's runner; the ones that crashed the process run as subprocesses.
"""
from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from lead1.cli import main


def lead1(*args):
    """Run ``lead1 ARGS`` in-process: (exit code, stderr, stdout)."""
    res = CliRunner().invoke(main, [str(a) for a in args])
    if res.exception is not None and not isinstance(res.exception, SystemExit):
        raise AssertionError(f"traceback: {res.exception!r}\n{res.stderr}")
    return res.exit_code, res.stderr, res.stdout


def lead1_process(*args, cwd=None):
    """Run ``lead1 ARGS`` as its own process (a crash would take pytest with it)."""
    return subprocess.run([sys.executable, "-m", "lead1.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=120, cwd=cwd)


def snapshot(directory: Path) -> dict:
    """Every file under ``directory``: its bytes and mode."""
    return {p.relative_to(directory): (p.read_bytes(), stat.S_IMODE(p.stat().st_mode))
            for p in sorted(directory.rglob("*")) if p.is_file()}


def one_error_line(code, err, match=None):
    """The command failed with exactly one ``lead1: error:`` line and nothing else."""
    assert code != 0
    lines = [x for x in err.splitlines() if x.strip()]
    assert len(lines) == 1 and lines[0].startswith("lead1: error: "), err
    assert "Traceback" not in err
    if match is not None:
        assert match in lines[0], lines[0]
    return lines[0]


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """A model learned by a short run (M.pl, M.experience.jsonl) and its experience as a
    transitions file T.jsonl."""
    d = tmp_path_factory.mktemp("made")
    code, err, _ = lead1("run", "8", "--epochs", "1", "--model-out", d / "M.pl")
    assert code == 0, err
    (d / "T.jsonl").write_bytes((d / "M.experience.jsonl").read_bytes())
    return d


@pytest.fixture
def work(made, tmp_path, monkeypatch):
    """A fresh copy of ``made`` as the current directory."""
    for p in made.iterdir():
        (tmp_path / p.name).write_bytes(p.read_bytes())
    monkeypatch.chdir(tmp_path)
    return tmp_path


# --- 1. an input destroyed by an output with the same path ------------------------------

@pytest.mark.parametrize("args,match", [
    (["run", "1", "--epochs", "1", "--model-in", "M.pl", "--out", "M.pl"],
     "--out M.pl is also the input --model-in"),
    (["run", "1", "--epochs", "1", "--model-in", "M.pl", "--trace", "M.experience.jsonl"],
     "--trace M.experience.jsonl is also the input the experience file of --model-in"),
    (["predict", "M.pl", "T.jsonl", "--out", "M.pl"], "--out M.pl is also the input M.pl"),
    (["predict", "M.pl", "T.jsonl", "--out", "./T.jsonl"], "is also the input T.jsonl"),
    (["learn", "T.jsonl", "--out", "T.jsonl"], "--out T.jsonl is also the input T.jsonl"),
    (["learn", "M.experience.jsonl", "--out", "M.pl"],
     "the experience file of --out M.experience.jsonl is also the input"),
    (["run", "8", "--epochs", "1", "--out", "X", "--trace", "X"],
     "--trace X is also the output --out"),
    (["run", "8", "--epochs", "1", "--out", "X", "--model-out", "X"],
     "--model-out X is also the output --out"),
    (["run", "8", "--epochs", "1", "--out", "X.experience.jsonl", "--model-out", "X.pl"],
     "is also the output --out"),
])
def test_an_output_never_names_an_input_or_another_output(work, args, match):
    before = snapshot(work)
    one_error_line(*lead1(*args)[:2], match=match)
    assert snapshot(work) == before


# --- 2. a failed run leaves existing outputs as they were -------------------------------

def test_a_failed_run_leaves_its_outputs_as_they_were(work):
    (work / "r.jsonl").write_text("earlier results\n")
    (work / "t.jsonl").write_text("earlier trace\n")
    (work / "damaged.pl").write_text("shape(5, 5).\nnext(1, foo).\n")
    before = snapshot(work)
    one_error_line(*lead1("run", "8", "--model-in", "damaged.pl", "--out", "r.jsonl",
                          "--trace", "t.jsonl", "--model-out", "M.pl")[:2],
                   match="damaged.pl:2: damaged model file")
    one_error_line(*lead1("run", "8", "--param", "p_rnd=2", "--trace", "t.jsonl",
                          "--out", "r.jsonl")[:2], match="p_rnd")
    assert snapshot(work) == before


def test_outputs_are_written_whole_with_the_usual_mode(work):
    old = os.umask(0o022)
    try:
        code, err, _ = lead1("run", "1", "--epochs", "2", "--out", "r.jsonl", "--trace",
                             "t.jsonl", "--model-out", "new.pl")
    finally:
        os.umask(old)
    assert code == 0, err
    for name in ("r.jsonl", "t.jsonl", "new.pl", "new.experience.jsonl"):
        assert stat.S_IMODE((work / name).stat().st_mode) == 0o644, name
    assert len((work / "r.jsonl").read_text().splitlines()) == 2
    assert not [p for p in work.iterdir() if p.name.startswith(".")]   # no temporary left


# --- 3. a special file is written in place ----------------------------------------------

def test_a_special_file_output_stays_a_device(work):
    before = os.stat(os.devnull)
    code, err, _ = lead1("learn", "T.jsonl", "--out", os.devnull)
    assert code == 0, err
    code, err, _ = lead1("run", "8", "--epochs", "1", "--out", os.devnull, "--trace",
                         os.devnull, "--model-out", os.devnull)
    assert code == 0, err
    after = os.stat(os.devnull)
    assert stat.S_ISCHR(after.st_mode) and after.st_rdev == before.st_rdev
    assert not Path(os.devnull + ".experience.jsonl").exists()


# --- 4. a term nested 30,000 deep: no segfault ------------------------------------------

@pytest.mark.parametrize("command", [["rules", "show"], ["predict"]])
def test_a_deeply_nested_term_is_refused_without_a_crash(work, command):
    text = (work / "M.pl").read_text()
    line = text.count("\n") + 1
    n = 30_000
    (work / "deep.pl").write_text(text + "foo(" + "f(" * n + "a" + ")" * n + ").\n"
                                  + "bar(" + "[" * n + "]" * n + ").\n")
    args = [*command, "deep.pl"] + (["T.jsonl"] if command == ["predict"] else [])
    proc = lead1_process(*args, cwd=work)
    one_error_line(proc.returncode, proc.stderr,
                   match=f"deep.pl:{line}: damaged model file: terms nested deeper than 1000")
    assert proc.returncode == 1


def test_a_clause_of_thousands_of_conditions_is_refused(work):
    conds = ", ".join("nth1(2, P, rock)" for _ in range(3000))
    (work / "long.pl").write_text("shape(5, 5).\nnext(1, right, P, rock) :- " + conds + ".\n")
    one_error_line(*lead1("rules", "show", "long.pl")[:2],
                   match="long.pl:2: damaged model file: a clause of 3000 conditions")


def test_brackets_in_quotes_and_comments_do_not_count(work):
    text = (work / "M.pl").read_text()
    deep = "(" * 2000
    (work / "q.pl").write_text(f"% {deep}\n/* {deep} */\n" + text)
    code, err, _ = lead1("rules", "show", "q.pl")
    assert code == 0, err


# --- 6. write errors: one line, before the work where it can be known -------------------

@pytest.mark.parametrize("args,match", [
    (["predict", "M.pl", "T.jsonl", "--out", "/missing/x"],
     "/missing/x: cannot write --out: no such directory /missing"),
    (["run", "8", "--trace", "/missing/x"], "/missing/x: cannot write --trace"),
    (["run", "8", "--model-out", "/missing/m.pl"], "/missing/m.pl: cannot write --model-out"),
    (["learn", "T.jsonl", "--out", "/missing/m.pl"], "/missing/m.pl: cannot write --out"),
])
def test_an_unwritable_output_is_one_line_before_the_work(work, args, match):
    before = snapshot(work)
    code, err, out = lead1(*args)
    one_error_line(code, err, match=match)
    assert "building" not in err and "lead1 learn:" not in err   # nothing learned first
    assert snapshot(work) == before


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")
@pytest.mark.parametrize("option,what", [("--out", "results file"), ("--trace", "trace file"),
                                          ("--model-out", "model file")])
def test_a_full_disk_is_one_line(work, option, what):
    before = snapshot(work)
    one_error_line(*lead1("run", "8", "--epochs", "1", option, "/dev/full")[:2],
                   match=f"/dev/full: cannot write {what}: No space left on device")
    assert snapshot(work) == before


def test_predict_to_a_full_disk_is_one_line(work):
    if not os.path.exists("/dev/full"):
        pytest.skip("no /dev/full")
    one_error_line(*lead1("predict", "M.pl", "T.jsonl", "--out", "/dev/full")[:2],
                   match="/dev/full: cannot write")


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes anywhere")
def test_a_read_only_directory_is_one_line_before_the_work(work):
    ro = work / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        one_error_line(*lead1("learn", "T.jsonl", "--out", ro / "m.pl")[:2],
                       match="permission denied")
    finally:
        ro.chmod(0o755)


# --- 7. a damaged model: file and line --------------------------------------------------

def _model_lines(work):
    return (work / "M.pl").read_text().split("\n")


def _clause_starts(lines, cell=None):
    """0-based indexes of the lines that start a next/4 clause (of ``cell``)."""
    head = "next(" if cell is None else f"next({cell}, "
    return [i for i, x in enumerate(lines) if x.startswith(head)]


def _clause(lines, i):
    """Lines i.. of the clause starting at line index i."""
    j = i
    while not lines[j].rstrip().endswith("."):
        j += 1
    return lines[i:j + 1]


def test_a_duplicated_clause_names_file_and_line(work):
    lines = _model_lines(work)
    i = _clause_starts(lines)[1]
    c = _clause(lines, i)
    damaged = lines[:i + len(c)] + c + lines[i + len(c):]
    (work / "dup.pl").write_text("\n".join(damaged))
    err = one_error_line(*lead1("rules", "show", "dup.pl")[:2])
    assert f"dup.pl:{i + len(c) + 1}: damaged model file:" in err
    assert "the same conditions as the clause at line" in err


def test_a_deleted_branch_names_file_and_line(work):
    lines = _model_lines(work)
    # the clause of an "other" branch (nth1(J, P, V1), \+ memberchk(V1, [a, ...])) and
    # the clause of its sibling branch a, deleted
    k = next(i for i, x in enumerate(lines) if "\\+ memberchk" in x)
    j = lines[k - 1].strip().split("(")[1].split(",")[0]
    first = lines[k][lines[k].index("[") + 1:].split(",")[0].split("]")[0]
    cell = lines[k - 2].split("(")[1].split(",")[0]
    victims = {n for i in _clause_starts(lines, cell) if i < k
               and lines[i + 1].strip().startswith(f"nth1({j}, P, {first})")
               for n in range(i, i + len(_clause(lines, i)))}
    assert victims
    (work / "del.pl").write_text("\n".join(x for n, x in enumerate(lines) if n not in victims))
    err = one_error_line(*lead1("predict", "del.pl", "T.jsonl")[:2])
    assert "del.pl:" in err and "damaged model file" in err and "inconsistent paths" in err


def test_a_changed_label_below_the_root_names_file_and_line(work):
    lines = _model_lines(work)
    k = next(i for i, x in enumerate(lines) if "\\+ memberchk" in x)
    lst = lines[k][lines[k].index("["):lines[k].index("]") + 1]
    labels = lst.strip("[]").split(", ")
    lines[k] = lines[k].replace(lst, "[" + ", ".join(labels[:-1]) + "]")
    (work / "mis.pl").write_text("\n".join(lines))
    err = one_error_line(*lead1("rules", "show", "mis.pl")[:2])
    assert "mis.pl:" in err and "the other branch excludes" in err
    assert "format/3" not in err


# --- 10. a model's vocabulary, its experience file, invalid UTF-8 -----------------------

def test_an_undeclared_label_in_a_model_file_is_refused(work):
    lines = _model_lines(work)
    i = next(i for i, x in enumerate(lines) if x.startswith("next(") and "P, L)" not in x
             and x.rstrip().endswith(") :-"))
    label = lines[i].rsplit(", ", 1)[1].split(")")[0]
    lines[i] = lines[i].replace(f", {label})", ", unicorn)")
    (work / "u.pl").write_text("\n".join(lines))
    one_error_line(*lead1("rules", "show", "u.pl")[:2],
                   match=f"u.pl:{i + 1}: damaged model file: unknown label unicorn")


def test_an_experience_file_that_disagrees_with_its_model_is_named(work):
    exp = work / "M.experience.jsonl"
    rows = [json.loads(x) for x in exp.read_text().splitlines()]
    rows[2]["next"][3] = "unicorn"
    exp.write_text("".join(json.dumps(r) + "\n" for r in rows))
    before = snapshot(work)
    one_error_line(*lead1("run", "8", "--epochs", "1", "--model-in", "M.pl",
                          "--out", "r.jsonl")[:2],
                   match="M.experience.jsonl:3: field 'next': cell 3 (0-based): 'unicorn' "
                         "is not a label of the model")
    assert snapshot(work) == before


def test_a_model_file_with_invalid_utf8_fails_in_one_line(work):
    (work / "bad.pl").write_bytes((work / "M.pl").read_bytes() + b"% caf\xe9\n")
    line = (work / "M.pl").read_text().count("\n") + 1
    proc = lead1_process("rules", "show", "bad.pl", cwd=work)
    one_error_line(proc.returncode, proc.stderr,
                   match=f"bad.pl:{line}: damaged model file: not UTF-8")
    assert "Warning" not in proc.stderr


# --- 8. parameters: integers, infinities, contradictions --------------------------------

@pytest.mark.parametrize("args,match", [
    (["--param", "max_depth=2.9"], "'max_depth' must be an integer"),
    (["--param", "plan_depth=True"], "'plan_depth' must be an integer"),
    (["--param", "node_cap=1e30"], "'node_cap' must be an integer"),
    (["--param", "node_budget=1e30"], "'node_budget' must be an integer"),
    (["--param", "time_limit=inf"], "'time_limit' must be a finite number"),
    (["--param", "time_limit=nan"], "'time_limit' must be a finite number"),
    (["--param", "learn_budget=-1"], "'learn_budget'"),
    (["--search", "shallowest", "--param", "search=paper"], "contradict"),
    (["--agent", "adp", "--param", "n_e=1.5"], "'n_e' must be an integer"),
])
def test_bad_parameters_are_one_line_and_leave_the_outputs(work, args, match):
    (work / "t.jsonl").write_text("earlier trace\n")
    (work / "r.jsonl").write_text("earlier results\n")
    before = snapshot(work)
    out = ["--out", "r.jsonl"] + ([] if "adp" in args else ["--trace", "t.jsonl"])
    one_error_line(*lead1("run", "8", "--epochs", "1", *args, *out)[:2], match=match)
    assert snapshot(work) == before


# --- 9. paths built from file content stay in the output directory ----------------------

def test_plot_never_writes_outside_its_directory(work):
    row = {"task": "/../../escaped", "agent": "lead1", "trial": 0, "seed": 0, "epoch": 0,
        "actions": 3, "optimal": 2, "reached": True}
    (work / "r.jsonl").write_text(json.dumps(row) + "\n")
    (work / "a" / "b").mkdir(parents=True)
    before = snapshot(work)
    one_error_line(*lead1("plot", "r.jsonl", "--out", "a/b")[:2],
                   match="results of task '/../../escaped': 'task-/../../escaped.png' "
                         "cannot name a file in a/b")
    assert snapshot(work) == before
    assert sorted(p.name for p in work.rglob("*")) == sorted(
        ["a", "b"] + [p.name for p in work.iterdir() if p.is_file()])


def test_plot_never_overwrites_its_results_file(work):
    row = {"task": "task08", "agent": "lead1", "trial": 0, "seed": 0, "epoch": 0,
           "actions": 3, "optimal": 2, "reached": True}
    (work / "table.md").write_text(json.dumps(row) + "\n")
    before = snapshot(work)
    one_error_line(*lead1("plot", "table.md", "--out", ".")[:2],
                   match="the output table.md of --out table.md is also the input RESULTS")
    assert snapshot(work) == before


# --- cosmetics ----------------------------------------------------------------------------

def test_a_run_error_is_one_line_without_a_blank_line_before_it(work):
    (work / "damaged.pl").write_text("shape(5, 5).\nnext(1, foo).\n")
    proc = lead1_process("run", "8", "--epochs", "1", "--model-in", "damaged.pl", cwd=work)
    assert proc.returncode == 1
    assert proc.stderr.startswith("lead1: error: damaged.pl:2: damaged model file")
    assert proc.stderr.count("\n") == 1


def test_a_task_file_with_a_byte_order_mark_says_so(work):
    (work / "bom.toml").write_bytes(b"\xef\xbb\xbf" + (Path(__file__).parent.parent / "tasks"
                                                      / "task01.toml").read_bytes())
    one_error_line(*lead1("show", "bom.toml")[:2],
                   match="bom.toml:1: the file starts with a byte-order mark (BOM)")


def test_a_cut_json_line_says_where_in_plain_words(work):
    (work / "j.jsonl").write_text('{"shape": [1, 1], "percept": ["abc\n')
    err = one_error_line(*lead1("learn", "j.jsonl", "--out", "j.pl")[:2],
                         match="j.jsonl:1: malformed JSON (Unterminated string starting at "
                               "column 31)")
    assert "at at" not in err


# --- 5. one command at a time on a reproduce or sweep directory -------------------------

def test_a_second_reproduce_on_a_held_directory_is_refused(tmp_path):
    from lead1.outputs import dir_lock

    out = tmp_path / "D"
    args = ["reproduce", "--out", out, "--tasks", "1", "--agents", "adp", "--trials", "1",
            "--epochs", "2", "--jobs", "1"]
    with dir_lock(out, "lead1 reproduce"):
        before = snapshot(out)
        one_error_line(*lead1(*args)[:2],
                       match=f"{out} is in use by pid {os.getpid()} (lead1 reproduce, since")
        assert snapshot(out) == before
    code, err, _ = lead1(*args)
    assert code == 0, err
    rows = [json.loads(x) for x in (out / "results.jsonl").read_text().splitlines()]
    assert [r["epoch"] for r in rows] == [0, 1]


# --- 11. bounded resources: the memo's memory, a learning budget per step ---------------

def _walk(n, seed=0):
    import numpy as np

    from lead1.envs.walks import random_walks

    return [(list(p), a, list(q))
            for p, a, q in random_walks(np.random.default_rng(seed), 5, n, 3)]


def test_evicting_the_memo_changes_no_tree(prolog):
    from lead1.model.world_model import WorldModel

    kept, evicted = WorldModel("mem_kept", (5, 5)), WorldModel("mem_evicted", (5, 5))
    opts = {**evicted.options(), "memo_memory": 1}
    prolog.query_once("lead1_api:set_model_options(M, P)", {"M": "mem_evicted", "P": opts})
    for p, a, q in _walk(60):
        kept.update(p, a, q)
        evicted.update(p, a, q)
    assert kept.trees() == evicted.trees()
    n = {m: prolog.query_once("(tree_reuse:memo_entries(M, N) -> true ; N = 0)",
                              {"M": m})["N"] for m in ("mem_kept", "mem_evicted")}
    assert n["mem_evicted"] < n["mem_kept"] / 4   # over 1 MB: forgotten, again and again


def test_a_spent_learning_budget_keeps_the_previous_trees(prolog):
    from lead1.model.world_model import WorldModel

    walk = _walk(200)
    m = WorldModel("budget", (5, 5))
    for p, a, q in walk[:150]:
        m.add(p, a, q)
    m.learn()
    before = m.trees()
    m.learn_budget = 1e-9
    m.set_trees(before)    # the options (now with the budget) travel with the trees
    rebuilt = []
    for p, a, q in walk[150:]:
        rebuilt += m.update(p, a, q)
    assert rebuilt                      # some trees mispredicted the new transitions ...
    assert m.trees() == before          # ... and, the budget spent, kept their version
    m.learn()                           # a whole learn within no budget: no tree at all
    assert m.trees() == {}
    assert m.stats()["without_tree"] == list(range(m.cells))   # 0-based: every cell


def test_the_learning_budget_is_a_parameter_of_the_agent(work):
    code, err, _ = lead1("run", "1", "--epochs", "1", "--param", "learn_budget=0.05",
                         "--out", "r.jsonl")
    assert code == 0, err
    assert len((work / "r.jsonl").read_text().splitlines()) == 1


# --- found beyond the list ----------------------------------------------------------------

@pytest.mark.parametrize("name,text,args,match", [
    ("d.jsonl", '{"shape": [5, 5], "percept": ' + "[" * 100_000 + "]" * 100_000 + "}\n",
     ["learn", "d.jsonl", "--out", "d.pl"], "d.jsonl:1: JSON nested too deeply"),
    ("d.toml", "x = " + "[" * 100_000 + "]" * 100_000 + "\n", ["show", "d.toml"],
     "d.toml: bad TOML: values nested too deeply"),
    ("r.jsonl", '{"task": ' + "[" * 100_000 + "]" * 100_000 + "}\n",
     ["plot", "r.jsonl", "--out", "p"], "r.jsonl:1: not a results row (JSON nested too deeply)"),
])
def test_deeply_nested_json_and_toml_are_one_line(work, name, text, args, match):
    (work / name).write_text(text)
    before = snapshot(work)
    one_error_line(*lead1(*args)[:2], match=match)
    assert snapshot(work) == before


def test_an_experience_file_in_the_way_is_found_before_the_learning(work):
    (work / "N.experience.jsonl").mkdir()
    one_error_line(*lead1("learn", "T.jsonl", "--out", "N.pl")[:2],
                   match="N.experience.jsonl: cannot write the experience file of --out: "
                         "it is a directory")
    assert not (work / "N.pl").exists()


def test_a_hard_link_to_an_input_is_the_input(work):
    os.link(work / "M.pl", work / "hard.pl")
    one_error_line(*lead1("predict", "M.pl", "T.jsonl", "--out", "hard.pl")[:2],
                   match="--out hard.pl is also the input M.pl")


def test_a_terminated_run_leaves_its_outputs_and_no_temporary_file(work):
    import signal
    import time

    (work / "r.jsonl").write_text("earlier\n")
    proc = subprocess.Popen([sys.executable, "-m", "lead1.cli", "run", "8", "--epochs", "400",
                             "--out", "r.jsonl", "--trace", "t.jsonl"], cwd=work,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not list(work.glob(".r.jsonl.*.tmp")) and time.monotonic() < deadline:
        time.sleep(0.1)
    time.sleep(0.5)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143 and err.strip() == "lead1: terminated", err
    assert (work / "r.jsonl").read_text() == "earlier\n"
    assert not (work / "t.jsonl").exists()
    assert not [p for p in work.iterdir() if p.name.startswith(".")]


def test_an_output_through_a_symbolic_link_writes_its_target(work):
    (work / "store").mkdir()
    (work / "store" / "r.jsonl").write_text("earlier\n")
    (work / "r.jsonl").symlink_to(work / "store" / "r.jsonl")
    code, err, _ = lead1("run", "8", "--epochs", "1", "--out", "r.jsonl")
    assert code == 0, err
    assert (work / "r.jsonl").is_symlink()
    assert len((work / "store" / "r.jsonl").read_text().splitlines()) == 1
    assert json.loads((work / "store" / "r.jsonl").read_text())["task"] == "task08"


def test_no_leaked_semaphore_warning_after_kill_9(tmp_path):
    import signal
    import time

    out = tmp_path / "D"
    proc = subprocess.Popen([sys.executable, "-m", "lead1.cli", "reproduce", "--out", out,
                             "--tasks", "8", "--agents", "lead1", "--trials", "4",
                             "--epochs", "30", "--jobs", "2"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not (out / "timings.jsonl").exists() and time.monotonic() < deadline:
        time.sleep(0.1)
    time.sleep(2)                       # the worker pool running
    proc.send_signal(signal.SIGKILL)
    _, err = proc.communicate(timeout=60)
    time.sleep(2)                       # the resource tracker's last words
    assert "leaked semaphore" not in err, err


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="no /proc")
def test_an_output_on_a_file_system_that_refuses_is_found_before_the_work(work):
    code, err, _ = lead1("learn", "T.jsonl", "--out", "/proc/m.pl")
    one_error_line(code, err, match="/proc/m.pl: cannot write --out:")
    assert "building" not in err


def test_an_experience_file_with_invalid_utf8_names_its_line(work):
    exp = work / "M.experience.jsonl"
    exp.write_bytes(exp.read_bytes() + b'{"shape": [5, 5], "percept": ["caf\xe9"]}\n')
    line = exp.read_bytes().count(b"\n")
    one_error_line(*lead1("run", "8", "--epochs", "1", "--model-in", "M.pl")[:2],
                   match=f"M.experience.jsonl:{line}: not UTF-8 text (byte 0xe9)")


def test_a_model_file_of_a_huge_view_is_refused_not_walked(work):
    (work / "huge.pl").write_text("shape(100000, 100000).\nactions([up]).\nlabels([a]).\n"
                                  "attributes([]).\nwraps(false).\n")
    one_error_line(*lead1("rules", "show", "huge.pl")[:2],
                   match="huge.pl:1: damaged model file: shape(100000, 100000): a view of "
                         "at most 10000 cells")


def test_a_dangling_symbolic_link_as_output_is_found_before_the_work(work):
    (work / "r.jsonl").symlink_to("/nonexistent/x")
    one_error_line(*lead1("run", "8", "--epochs", "1", "--out", "r.jsonl")[:2],
                   match="/nonexistent/x: cannot write --out: no such directory /nonexistent")
