"""The rules every output follows (lead1.outputs): distinct from inputs, whole or absent,
special files in place, one-line write errors, one command per results directory."""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import pytest

from lead1.errors import InputError, OutputError
from lead1.outputs import (LOCK_NAME, check_paths, check_writable, dir_lock, inside,
                           whole_path, write_text, write_whole)


def test_an_output_naming_an_input_is_refused(tmp_path):
    model = tmp_path / "m.pl"
    model.write_text("shape(1, 1).\n")
    with pytest.raises(InputError, match=r"--out .*m\.pl is also the input MODEL_FILE"):
        check_paths({"MODEL_FILE": model}, {"--out": model})


def test_an_output_naming_an_input_through_another_spelling_is_refused(tmp_path, monkeypatch):
    model = tmp_path / "m.pl"
    model.write_text("x")
    (tmp_path / "link.pl").symlink_to(model)
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InputError, match="is also the input"):
        check_paths({"MODEL_FILE": "m.pl"}, {"--out": "./link.pl"})


def test_two_outputs_on_one_new_path_are_refused(tmp_path):
    out = tmp_path / "new.jsonl"
    with pytest.raises(InputError, match="--trace .* is also the output --out"):
        check_paths({}, {"--out": out, "--trace": out})


def test_distinct_paths_and_special_files_pass(tmp_path):
    check_paths({"T": tmp_path / "t.jsonl"},
                {"--out": tmp_path / "a", "--trace": os.devnull, "--model-out": os.devnull})


def test_a_failed_write_leaves_the_old_file_as_it_was(tmp_path):
    f = tmp_path / "r.jsonl"
    f.write_text("earlier results\n")
    with pytest.raises(RuntimeError):
        with write_whole(f) as fh:
            fh.write("half of the new")
            raise RuntimeError("the run failed")
    assert f.read_text() == "earlier results\n"
    assert [p.name for p in tmp_path.iterdir()] == ["r.jsonl"]   # no temporary left


def test_a_whole_write_replaces_and_keeps_the_usual_mode(tmp_path):
    f = tmp_path / "new.txt"
    old = os.umask(0o022)
    try:
        write_text(f, "hello\n")
    finally:
        os.umask(old)
    assert f.read_text() == "hello\n"
    assert f.stat().st_mode & 0o777 == 0o644


def test_a_special_file_is_written_in_place():
    with whole_path(os.devnull) as p:
        assert str(p) == os.devnull
    with write_whole(os.devnull) as fh:
        fh.write("gone")
    assert not os.path.isfile(os.devnull)          # still the device


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")
def test_a_full_disk_is_one_line_naming_the_path():
    with pytest.raises(OutputError, match=r"^/dev/full: cannot write results: No space left"):
        with write_whole("/dev/full", "results") as fh:
            fh.write("x" * 100_000)


def test_a_missing_directory_is_found_before_the_work(tmp_path):
    with pytest.raises(OutputError, match="no such directory"):
        check_writable(tmp_path / "missing" / "x.pl", "model")
    with pytest.raises(OutputError, match="is a directory"):
        check_writable(tmp_path, "model")
    check_writable(tmp_path / "x.pl")


def test_a_write_into_a_missing_directory_is_one_line(tmp_path):
    with pytest.raises(OutputError, match=r"missing/x\.txt: cannot write output: No such file"):
        write_text(tmp_path / "missing" / "x.txt", "x")


def test_names_from_file_content_stay_inside_the_directory(tmp_path):
    assert inside(tmp_path, "task-08.png") == tmp_path / "task-08.png"
    for bad in ("/../../escaped.png", "../x.png", "a/b.png", "..", ""):
        with pytest.raises(InputError, match="outside"):
            inside(tmp_path, bad)


def test_a_second_holder_of_a_directory_is_refused_with_the_holder(tmp_path):
    with dir_lock(tmp_path, "lead1 reproduce"):
        with pytest.raises(OutputError, match=r"is in use by pid \d+ \(lead1 reproduce"):
            with dir_lock(tmp_path, "lead1 reproduce"):
                pass
    with dir_lock(tmp_path, "again"):           # released after the block
        pass


def test_the_lock_dies_with_a_killed_process(tmp_path):
    code = textwrap.dedent(f"""
        import os, sys
        from lead1.outputs import dir_lock
        with dir_lock({str(tmp_path)!r}, "holder"):
            print("held", flush=True)
            sys.stdin.readline()
    """)
    p = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE,
                         stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "held"
    with pytest.raises(OutputError, match="in use"):
        with dir_lock(tmp_path, "second"):
            pass
    p.kill()
    p.wait()
    with dir_lock(tmp_path, "after kill -9"):
        assert (tmp_path / LOCK_NAME).exists()
