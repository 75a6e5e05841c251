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
     "--trace M.experience.jsonl is also the experience file of --model-in (an input)"),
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
                   match="M.experience.jsonl:3: field 'next': cell 4: 'unicorn' "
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
                   match="--out table.md is also the input RESULTS: choose another file for --out")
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


def test_one_learn_keeps_the_memo_within_its_bound(prolog):
    """The bound holds within one learn of many cells, not only from one learn to the
    next: the memo is forgotten between cells once over it (a network of 53 variables
    and 80,000 instances grew past 2 GB in one learn), and the trees are the same."""
    import numpy as np

    from lead1.envs.walks import random_walks
    from lead1.model.world_model import WorldModel

    # a 9x9 view: a learn's memo passes 1 MB after a few of its 81 cells
    walk = [(list(p), a, list(q))
            for p, a, q in random_walks(np.random.default_rng(0), 9, 600, 20)]
    trees, stats = {}, {}
    for name, mb in (("learn_kept", 512), ("learn_evicted", 1)):
        m = WorldModel(name, (9, 9), search="shallowest")
        m.add_many(walk)
        prolog.query_once("lead1_api:learn(M, O)", {"M": name,
                                                    "O": {**m.options(), "memo_memory": mb}})
        trees[name], stats[name] = m.trees(), m.stats()["learner"]
    assert trees["learn_kept"] == trees["learn_evicted"]
    kept, evicted = stats["learn_kept"], stats["learn_evicted"]
    assert kept["memo_entries"] == kept["nodes"]            # never forgotten
    assert evicted["memo_entries"] < evicted["nodes"] / 4   # forgotten within the learn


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



def _learn_inferences(prolog, labels, search):
    """Prolog inferences of one learn of a 1x2 world whose percepts are ``labels``
    distinct labels (each transition shows new ones), in search order ``search``."""
    from lead1.model.vocabulary import Vocabulary
    from lead1.model.world_model import WorldModel

    names = [f"v{k}" for k in range(labels)]
    name = f"vocab_{search}_{labels}"
    m = WorldModel(name, Vocabulary((1, 2), actions=("go",), labels=tuple(names)),
                   search=search)
    m.add_many(([names[2 * i], names[2 * i + 1]], "go",
                [names[2 * i + 1], names[(2 * i + 2) % labels]]) for i in range(labels // 2))
    return prolog.query_once("statistics(inferences, I0), lead1_api:learn(M, O), "
                             "statistics(inferences, I1), I is I1 - I0",
                             {"M": name, "O": m.options()})["I"]


@pytest.mark.parametrize("search", ["paper", "shallowest"])
def test_learning_work_grows_linearly_with_the_vocabulary(prolog, search):
    # Issue 24 as reported: "learning time grows quadratically with the vocabulary (a
    # 1x2 world: 21 s with 8,000 labels, over 200 s with 20,000)". Counted in inferences,
    # not seconds: twice the labels (and transitions) are about twice the work (it was
    # four times: every class tested at every child, conflict pairs over all classes).
    small, large = (_learn_inferences(prolog, n, search) for n in (1000, 2000))
    assert large / small < 2.5, (small, large)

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


# ========================================================================================
# Round two (issue 24): each defect as reported, from the CLI where it was found there.
# ========================================================================================

TASKS = Path(__file__).resolve().parent.parent / "tasks"


def task_copy(path: Path, n: int = 1) -> Path:
    """A copy of the shipped task n at ``path`` (whatever its name)."""
    path.write_bytes((TASKS / f"task{n:02d}.toml").read_bytes())
    return path


def refused(proc, match=None):
    """A subprocess that failed with one ``lead1: error:`` line (and no traceback)."""
    return one_error_line(proc.returncode, proc.stderr, match=match)


# --- R1. outputs never overwrite the task file ------------------------------------------

@pytest.mark.parametrize("args,match", [
    (["run", "t.toml", "--epochs", "1", "--out", "t.toml"], "--out t.toml is also the input TASK"),
    (["run", "t.toml", "--epochs", "1", "--trace", "t.toml"], "--trace t.toml is also the input TASK"),
    (["run", "t.toml", "--epochs", "1", "--model-out", "t.toml"],
     "--model-out t.toml is also the input TASK"),
    (["run", "t.toml", "--epochs", "1", "--agent", "adp", "--out", "t.toml"],
     "--out t.toml is also the input TASK"),
    (["show", "t.toml", "--gif", "t.toml"], "--gif t.toml is also the input TASK"),
])
def test_an_output_never_overwrites_the_task_file(work, args, match):
    task_copy(work / "t.toml")
    before = snapshot(work)
    refused(lead1_process(*args, cwd=work), match=match)
    assert snapshot(work) == before


def test_reproduce_never_overwrites_its_task_files(work):
    d = work / "D"
    d.mkdir()
    task_copy(d / "table.md", 1)
    task_copy(d / "task-01.png", 1)
    task_copy(d / "timings.jsonl", 2)
    before = snapshot(work)
    for task, match in (("D/table.md", "--out D/table.md is also the input --tasks D/table.md"),
                        ("D/task-01.png", "--out D/task-01.png is also the input --tasks"),
                        ("D/timings.jsonl", "--out D/timings.jsonl is also the input --tasks")):
        refused(lead1_process("reproduce", "--tasks", task, "--out", "D", "--trials", "1",
                              "--epochs", "1", "--agents", "qlearning", "--jobs", "1",
                              cwd=work), match=match)
    assert snapshot(work) == before


def test_a_sweep_never_overwrites_the_task_files_it_names(work):
    d = work / "D"
    d.mkdir()
    task_copy(d / "sweep.png", 1)
    (work / "s.toml").write_text('tasks = ["D/sweep.png"]\ntrials = 1\nepochs = 1\n\n'
                                 '[agents.qlearning]\nepsilon = [0.1]\n')
    before = snapshot(work)
    refused(lead1_process("sweep", "s.toml", "--out", "D", "--jobs", "1", cwd=work),
            match="--out D/sweep.png is also the input SPEC's task ")
    assert snapshot(work) == before


# --- R2. the GIFs of --record are checked against every other file ------------------------

def test_a_record_gif_never_overwrites_the_results(work):
    (work / "d").mkdir()
    before = snapshot(work)
    refused(lead1_process("run", "--env", "lead1/Task01-v0", "--epochs", "1", "--record", "d",
                          "--out", "d/task01-lead1-trial0-epoch000.gif", cwd=work),
            match="--record d/task01-lead1-trial0-epoch000.gif is also the output --out")
    assert snapshot(work) == before


def test_a_record_gif_never_overwrites_the_model_in(work):
    (work / "d").mkdir()
    (work / "d" / "task08-lead1-trial0-epoch000.gif").write_bytes((work / "M.pl").read_bytes())
    before = snapshot(work)
    refused(lead1_process("run", "8", "--epochs", "1", "--record", "d", "--model-in",
                          "d/task08-lead1-trial0-epoch000.gif", cwd=work),
            match="is also the input --model-in")
    assert snapshot(work) == before


# --- R3. the model's experience file is the model's -------------------------------------

def test_predict_never_overwrites_the_models_experience(work):
    before = snapshot(work)
    refused(lead1_process("predict", "M.pl", "T.jsonl", "--out", "M.experience.jsonl",
                          cwd=work),
            match="--out M.experience.jsonl is also the experience file of M.pl (an input)")
    assert snapshot(work) == before
    proc = lead1_process("run", "8", "--epochs", "1", "--model-in", "M.pl", cwd=work)
    assert proc.returncode == 0, proc.stderr


# --- R4. --record's target is checked before the run -------------------------------------

@pytest.mark.parametrize("record,out,match", [
    ("same", "same", "--out same is also the output --record"),
    (os.devnull, "r.jsonl", f"{os.devnull}: cannot write --record: it is a device or FIFO, "
                            f"not a directory"),
])
def test_the_record_directory_is_checked_before_the_run(work, record, out, match):
    (work / "f.txt").write_text("mine\n")
    before = snapshot(work)
    proc = lead1_process("run", "1", "--epochs", "3", "--record", record, "--out", out,
                         cwd=work)
    refused(proc, match=match)
    assert "wrote" not in proc.stdout and snapshot(work) == before   # nothing ran


# --- R6. a kill -9 leaves no temporary file that nothing removes ------------------------

def test_temporary_files_of_a_killed_run_are_removed_by_the_next(work):
    import signal
    import time

    proc = subprocess.Popen([sys.executable, "-m", "lead1.cli", "run", "8", "--epochs", "400",
                             "--out", "r.jsonl", "--trace", "t.jsonl", "--model-out", "m.pl"],
                            cwd=work, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while not list(work.glob(".*.tmp")) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert list(work.glob(".*.tmp")), "the run never opened its outputs"
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    assert list(work.glob(".*.tmp"))          # what SIGKILL leaves: no handler ran
    done = lead1_process("run", "8", "--epochs", "1", "--out", "r.jsonl", "--trace",
                         "t.jsonl", "--model-out", "m.pl", cwd=work)
    assert done.returncode == 0, done.stderr
    assert list(work.glob(".*.tmp")) == []


def test_a_model_and_its_experience_use_one_temporary_file_each(work):
    """The experience file was written as the temporary of a temporary
    (``..m.experience.jsonl.X.tmp.Y.tmp``): a process killed mid-save now leaves one
    temporary per output, named after the output, which the next save removes."""
    script = (
        "import os, lead1.outputs as o\n"
        "from lead1.model.world_model import load_model_file\n"
        "m = load_model_file('M.pl', 'k')\n"
        "m.load_experience('M.experience.jsonl')\n"
        "o.os.replace = lambda *a: os._exit(9)   # as if killed before the rename\n"
        "m.save_files('m.pl')\n")
    proc = subprocess.run([sys.executable, "-c", script], cwd=work, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 9, proc.stderr
    left = sorted(p.name for p in work.glob(".*.tmp"))
    assert len(left) == 2 and all(not n.startswith("..") for n in left), left
    assert {n.split(".lead1-")[0] for n in left} == {".m.experience.jsonl", ".m.pl"}
    from lead1.model.world_model import load_model_file
    m = load_model_file(work / "M.pl", "k2")
    m.save_files(work / "m.pl")
    assert list(work.glob(".*.tmp")) == []


# --- R7. devices, FIFOs, huge files: refused in one line, never read -----------------

DEV_ZERO = "/dev/zero"


@pytest.mark.parametrize("args,match", [
    (["learn", DEV_ZERO, "--out", "m.pl"], "/dev/zero: is a device, not a regular file"),
    (["predict", "M.pl", DEV_ZERO], "/dev/zero: is a device, not a regular file"),
    (["predict", DEV_ZERO, "T.jsonl"], "/dev/zero: is a device, not a regular file"),
    (["rules", "show", DEV_ZERO], "/dev/zero: is a device"),
    (["run", DEV_ZERO, "--epochs", "1"], "/dev/zero: is a device"),
    (["run", "8", "--epochs", "1", "--model-in", DEV_ZERO], "/dev/zero: is a device"),
    (["show", DEV_ZERO], "/dev/zero: is a device"),
    (["plot", DEV_ZERO, "--out", "P"], "/dev/zero: is a device"),
    (["reproduce", "--tasks", DEV_ZERO, "--out", "D", "--trials", "1"], "/dev/zero: is a device"),
    (["sweep", DEV_ZERO, "--out", "D"], "/dev/zero: is a device"),
])
def test_dev_zero_as_an_input_is_one_line(work, args, match):
    proc = lead1_process(*args, cwd=work)
    refused(proc, match=match)


def test_dev_zero_named_in_a_sweep_or_to_gym_is_one_line(work):
    (work / "s.toml").write_text('tasks = ["/dev/zero"]\ntrials = 1\n\n'
                                 '[agents.qlearning]\nepsilon = [0.1]\n')
    refused(lead1_process("sweep", "s.toml", "--out", "D", cwd=work), match="/dev/zero: is a device")
    script = ("import gymnasium as gym, lead1\n"
              "from lead1.errors import InputError\n"
              "try:\n    gym.make('lead1/Grid-v0', task='/dev/zero')\n"
              "except InputError as e:\n    print(e)\n")
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0 and "/dev/zero: is a device" in proc.stdout, proc.stderr


def test_a_fifo_without_a_writer_is_one_line_not_a_hang(work):
    os.mkfifo(work / "fifo")
    for args in (["learn", "fifo", "--out", "m.pl"], ["run", "fifo"], ["plot", "fifo", "--out", "P"],
                 ["predict", "fifo", "T.jsonl"]):
        refused(lead1_process(*args, cwd=work), match="fifo: is a FIFO (named pipe), not a regular file")


def test_an_input_over_its_bound_is_refused_unread(work):
    big = work / "big.toml"
    with open(big, "wb") as fh:     # sparse: 2 MiB of nothing, over the 1 MiB of a task file
        fh.truncate(2 * 2**20)
    refused(lead1_process("show", "big.toml", cwd=work),
            match="big.toml: 2 MiB: a task file is at most 1 MiB")


# --- R10, R11. operators, NUL and DEL as actions and labels: quoted, read back -----------

HOSTILE_ACTIONS = [":-", "-", "+", "*", "=", "\\+", "->", "-->", "?-", "dynamic"]
HOSTILE_LABELS = ["table", "discontiguous", "$", "^", ":", "@", ">>", "=..", "?", "\\",
                  "a\x00b", "\x7f", "end_of_file", "|", ",", "[]", "{}", "'", "0'", "%", "/*",
                  "X", "_", "1", "0.5", "\"", "`"]


def pl_atom(s: str) -> str:
    """``s`` as a quoted Prolog atom (for a query file)."""
    out = []
    for c in s:
        if c in "\\'":
            out.append("\\" + c)
        elif ord(c) < 0x20 or ord(c) == 0x7F:
            out.append(f"\\x{ord(c):x}\\")
        else:
            out.append(c)
    return "'" + "".join(out) + "'"


def hostile_transitions(actions, labels) -> list[str]:
    """A 1x2 world in which every action maps every label to another: each atom is a
    test or a leaf of some tree."""
    return [json.dumps({"shape": [1, 2], "percept": [lab, labels[0]], "action": a,
                        "next": [labels[(i + j) % len(labels)], labels[0]]})
            for i, a in enumerate(actions) for j, lab in enumerate(labels)]


def test_operators_and_control_characters_survive_a_model_file(work):
    from conftest import plain_next

    lines = hostile_transitions(HOSTILE_ACTIONS, HOSTILE_LABELS)
    (work / "ops.jsonl").write_text("\n".join(lines) + "\n")
    proc = lead1_process("learn", "ops.jsonl", "--out", "ops.pl", cwd=work)
    assert proc.returncode == 0, proc.stderr
    proc = lead1_process("predict", "ops.pl", "ops.jsonl", cwd=work)
    assert proc.returncode == 0, proc.stderr
    assert "100.0% of next cells right" in proc.stderr
    proc = lead1_process("rules", "show", "ops.pl", cwd=work)
    assert proc.returncode == 0, proc.stderr
    # plain swipl reads every clause, and its next/4 answers what the transitions say
    queries = [([pl_atom(x) for x in json.loads(t)["percept"]], pl_atom(json.loads(t)["action"]))
               for t in lines]
    got = plain_next(work / "ops.pl", queries)
    assert got == [json.loads(t)["next"] for t in lines]


def test_spaces_newlines_and_separators_in_labels_survive_a_model_file(work):
    lines = hostile_transitions(["go", "a b"], ["a b", "a\nb", "\u2028", "\u00e9", "\t", " "])
    (work / "sp.jsonl").write_text("\n".join(lines) + "\n")
    proc = lead1_process("learn", "sp.jsonl", "--out", "sp.pl", cwd=work)
    assert proc.returncode == 0, proc.stderr
    proc = lead1_process("predict", "sp.pl", "sp.jsonl", cwd=work)
    assert proc.returncode == 0 and "100.0% of next cells right" in proc.stderr, proc.stderr


# --- R12. end_of_file and the reserved label in model files ------------------------------

def test_end_of_file_in_a_model_file_is_refused(work):
    lines = (work / "M.pl").read_text().split("\n")
    at = next(i for i, x in enumerate(lines) if x.startswith("next("))
    lines.insert(at, "end_of_file.")
    (work / "eof.pl").write_text("\n".join(lines))
    one_error_line(*lead1("rules", "show", "eof.pl")[:2],
                   match=f"eof.pl:{at + 1}: damaged model file: end_of_file before the end "
                         f"of the file")


def test_a_final_end_of_file_is_harmless(work):
    (work / "eof.pl").write_text((work / "M.pl").read_text() + "end_of_file.\n")
    code, err, out = lead1("rules", "show", "eof.pl")
    assert code == 0, err


@pytest.mark.parametrize("edit,match", [
    (lambda t: t.replace("labels([", "labels([unknown, ", 1), "the label unknown is reserved"),
    (lambda t: t + "next(1, up, _, unknown).\n", "unknown label unknown"),
])
def test_the_reserved_label_unknown_is_refused_in_a_model_file(work, edit, match):
    (work / "u.pl").write_text(edit((work / "M.pl").read_text()))
    one_error_line(*lead1("rules", "show", "u.pl")[:2], match=match)


# --- R13. tracebacks and raw errors, now one line ---------------------------------------

@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")
@pytest.mark.parametrize("args", [["tasks"], ["--help"], ["--version"], ["run", "--help"],
                                  ["show", "1"]])
def test_a_stdout_that_cannot_be_written_is_one_line(args):
    with open("/dev/full", "w") as full:
        proc = subprocess.run([sys.executable, "-m", "lead1.cli", *args], stdout=full,
                              stderr=subprocess.PIPE, text=True, timeout=120)
    refused(proc, match="cannot write to standard output: No space left on device")


@pytest.mark.parametrize("args,match", [
    (["learn", "T.jsonl", "--out", "x" * 300 + ".pl"], "cannot write --out: File name too long"),
    (["run", "1", "--epochs", "1", "--out", "d/" * 2100 + "r.jsonl"], "cannot write --out"),
    (["rules", "show", "x" * 300 + ".pl"], "cannot read model file (File name too long)"),
    (["predict", "M.pl", "y" * 300 + ".jsonl"], "File name too long"),
])
def test_a_path_too_long_is_one_line(work, args, match):
    refused(lead1_process(*args, cwd=work), match=match)


def test_a_sweep_file_nested_900_deep_is_one_line(work):
    (work / "deep.toml").write_text("tasks = " + "[" * 950 + "1" + "]" * 950 + "\n")
    refused(lead1_process("sweep", "deep.toml", "--out", "D", cwd=work),
            match="deep.toml: bad TOML: values nested too deeply")


def test_a_5000_digit_integer_in_a_transitions_shape_is_one_line(work):
    (work / "big.jsonl").write_text('{"shape": [' + "9" * 5000 + ', 1], "percept": ["a"], '
                                    '"action": "x", "next": ["a"]}\n')
    refused(lead1_process("learn", "big.jsonl", "--out", "m.pl", cwd=work),
            match="big.jsonl:1: malformed JSON (an integer too long to read)")


def test_a_lone_surrogate_label_is_one_line(work):
    (work / "s.jsonl").write_text('{"shape": [1, 1], "percept": ["\\ud800"], "action": "x", '
                                  '"next": ["a"]}\n')
    refused(lead1_process("learn", "s.jsonl", "--out", "m.pl", cwd=work),
            match="s.jsonl:1: field 'percept': cell 1: \"\\ud800\" holds a lone surrogate")


@pytest.mark.parametrize("task,match", [("a\x00b", "control characters"),
                                        ("t" * 300, "at most 200 bytes")])
def test_plot_of_a_task_name_no_file_can_have_is_one_line(work, task, match):
    row = {"task": task, "agent": "lead1", "trial": 0, "seed": 0, "epoch": 0, "actions": 3,
           "optimal": 2, "reached": True}
    (work / "r.jsonl").write_text(json.dumps(row) + "\n")
    refused(lead1_process("plot", "r.jsonl", "--out", "P", cwd=work), match=match)
    assert not (work / "P").exists()


def test_show_with_a_negative_seed_is_refused_by_the_option(work):
    proc = lead1_process("show", "1", "--seed", "-1", cwd=work)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "'--seed': -1 is not in the range" in proc.stderr


def test_gym_make_with_a_task_that_is_no_task_is_one_error():
    import gymnasium as gym
    import lead1  # noqa: F401
    from lead1.errors import InputError

    with pytest.raises(InputError, match="task: expected a task number 1-10"):
        gym.make("lead1/Grid-v0", task=True)


def test_a_model_in_that_does_not_fit_the_env_is_one_line(work):
    lines = [json.dumps({"shape": [1, 2], "attributes": ["carrying"],
                         "percept": ["ground", "sand", "none"], "action": a,
                         "next": ["sand", "ground", "none"]}) for a in ("up", "down")]
    (work / "a.jsonl").write_text("\n".join(lines) + "\n")
    assert lead1_process("learn", "a.jsonl", "--out", "a.pl", cwd=work).returncode == 0
    refused(lead1_process("run", "1", "--epochs", "1", "--model-in", "a.pl", cwd=work),
            match="a.pl: the model's percepts end in the attributes [carrying], this env's in "
                  "[none]: the model does not fit the env")


# --- R15. silently wrong, now refused or right -------------------------------------------

def test_a_task_id_refuses_another_task():
    import gymnasium as gym
    import lead1  # noqa: F401
    from lead1.errors import InputError

    assert gym.make("lead1/Task01-v0").unwrapped.task.name == "task01"
    with pytest.raises(InputError, match="lead1/Task01-v0 is task 1: it takes no other task"):
        gym.make("lead1/Task01-v0", task=8)


@pytest.mark.parametrize("kind", ["directory", "fifo", "device"])
def test_an_experience_file_that_is_not_a_file_is_refused(work, kind):
    exp = work / "M.experience.jsonl"
    exp.unlink()
    if kind == "directory":
        exp.mkdir()
    elif kind == "fifo":
        os.mkfifo(exp)
    else:
        exp.symlink_to(DEV_ZERO)
    proc = lead1_process("run", "8", "--epochs", "1", "--model-in", "M.pl", cwd=work)
    refused(proc, match="M.experience.jsonl: is ")
    assert "not a regular file: an experience file must be a regular file" in proc.stderr


def test_record_epochs_without_record_is_refused(work):
    refused(lead1_process("run", "1", "--epochs", "1", "--record-epochs", "0", cwd=work),
            match="--record-epochs: only with --record DIR")


def test_terminal_escapes_in_labels_are_shown_escaped(work):
    esc = "\x1b]0;pwned\x07\x1b[2J"
    lines = [json.dumps({"shape": [1, 2], "percept": p, "action": "go", "next": [esc, esc]})
             for p in ([esc, "b"], ["b", esc])]
    (work / "e.jsonl").write_text("\n".join(lines) + "\n")
    assert lead1_process("learn", "e.jsonl", "--out", "e.pl", cwd=work).returncode == 0
    proc = lead1_process("rules", "show", "e.pl", cwd=work)
    assert proc.returncode == 0, proc.stderr
    assert "\x1b" not in proc.stdout and "\\x1b]0;pwned\\x07" in proc.stdout
    proc = lead1_process("rules", "show", "e.pl", "--action", esc, cwd=work)
    refused(proc)
    assert "\x1b" not in proc.stderr and "\\x1b" in proc.stderr


def test_out_dev_stdout_into_a_pipe_writes_the_rows(work):
    proc = lead1_process("run", "1", "--epochs", "2", "--out", "/dev/stdout", cwd=work)
    assert proc.returncode == 0, proc.stderr
    rows = [json.loads(x) for x in proc.stdout.splitlines() if x.startswith("{")]
    assert [r["epoch"] for r in rows] == [0, 1]


# --- cosmetic: the wording of the messages ----------------------------------------------

def test_a_bom_in_a_sweep_or_transitions_file_says_so(work):
    (work / "b.toml").write_bytes(b"\xef\xbb\xbf" + (Path(__file__).parent / "data"
                                                    / "sweep_small.toml").read_bytes())
    refused(lead1_process("sweep", "b.toml", "--out", "D", cwd=work),
            match="b.toml:1: the file starts with a byte-order mark (BOM)")
    (work / "b.jsonl").write_bytes(b"\xef\xbb\xbf" + (work / "T.jsonl").read_bytes())
    refused(lead1_process("learn", "b.jsonl", "--out", "m.pl", cwd=work),
            match="b.jsonl:1: the file starts with a byte-order mark (BOM)")


def test_model_file_messages_show_no_prolog_internals(work):
    text = (work / "M.pl").read_text()
    (work / "v.pl").write_text(text + "next(1, up, P, rock) :- foo(P, Q, _).\n")
    line = one_error_line(*lead1("rules", "show", "v.pl")[:2], match="cannot read the condition")
    assert "foo(A, B, C)" in line and "_G" not in line and not any(
        f"_{d}" in line for d in "0123456789")
    lines = text.split("\n")
    i = next(k for k, x in enumerate(lines) if x.startswith("next(2, "))
    lines.insert(i, "next(2, A, P, rock) :- A = up, nth1(3, P, rock).")
    (work / "w.pl").write_text("\n".join(lines))
    line = one_error_line(*lead1("rules", "show", "w.pl")[:2], match="inconsistent paths")
    assert "eq(" not in line and "cell(" not in line


def test_a_variable_as_a_clause_body_is_refused(work):
    (work / "b.pl").write_text((work / "M.pl").read_text() + "next(1, up, P, rock) :- B.\n")
    one_error_line(*lead1("rules", "show", "b.pl")[:2],
                   match="damaged model file: a clause body cannot be a variable")


def test_unknown_actions_are_named_with_the_files_actions_in_its_order(work):
    (work / "a.pl").write_text((work / "M.pl").read_text() + "next(1, jump, _, rock).\n")
    one_error_line(*lead1("rules", "show", "a.pl")[:2],
                   match="unknown action jump: the file declares actions [up, down, left, right]")


def test_a_fifo_as_model_file_is_not_called_missing(work):
    os.mkfifo(work / "m.pl")
    refused(lead1_process("rules", "show", "m.pl", cwd=work),
            match="m.pl: is a FIFO (named pipe), not a regular file: a model file must be")


def test_time_limit_inf_is_no_limit(work):
    proc = lead1_process("learn", "T.jsonl", "--out", "m.pl", "--time-limit", "inf", cwd=work)
    assert proc.returncode == 0, proc.stderr


def test_a_huge_seed_keeps_the_results_row_whole(work):
    # Issue 24, cosmetic: a seed of 100 digits was cut at its column's edge
    # ("10000000000000000000000000000…"), unreadable; it is now its first and last
    # digits and how many there are, and the row keeps every column.
    code, err, out = lead1("run", "1", "--seed", 10 ** 99, "--epochs", "1",
                           "--agent", "qlearning")
    assert code == 0, err
    (row,) = [x for x in out.splitlines() if x.split()[:1] == ["0"]]
    assert row.split()[1:4] == ["10000000\u20260000", "(100", "digits)"]
    assert row.split()[4] == "1/1"


def test_a_huge_total_keeps_the_progress_line_whole():
    # Issue 24, cosmetic: with --epochs 10**30 the counts took the line (the task and
    # the unit cut to "on t…" and "e…", the time left gone); they are now 1.00e30.
    import io

    from rich.console import Console

    from lead1.cli.common import Bars

    bars = Bars([("epochs", "[bold]qlearning[/] on task01", "epochs", True)],
                terminal_only=True)         # not a terminal here: nothing drawn
    bars.start(epochs=10 ** 30)
    bars.set("epochs", 138020)
    text = io.StringIO()
    Console(file=text, width=80).print(bars.progress.make_tasks_table(bars.progress.tasks))
    line = text.getvalue().strip()
    bars.stop()
    assert "qlearning on task01" in line and "138020/1.00e30 epochs" in line, line
    assert "\u2026" not in line, line
