"""The janus bridge: the one module that imports ``janus_swi``.

It finds the SWI-Prolog home that janus was built against, consults the project's Prolog
API (``prolog/lead1_api.pl``, which loads every other module) once, and turns Prolog exceptions into :class:`lead1.errors.PrologError` carrying
Prolog's own message. Query strings stay constant (janus caches them parsed); data goes in
a fresh input dict per call (janus writes ``truth`` into it).

Imported lazily by the commands that need Prolog, so ``lead1 --help`` never starts it.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from lead1.errors import PrologError, SetupError

NEEDED = "9.1.12"
#: the one Prolog module Python calls (it loads the rest)
API = "lead1_api.pl"

_janus = None


def prolog_dir() -> Path:
    """Where the project's ``.pl`` files are: the checkout's ``prolog/`` or the installed copy."""
    here = Path(__file__).resolve().parent.parent      # the package: lead1/model/..
    for cand in (here.parent / "prolog", here / "prolog_src"):
        if cand.is_dir():
            return cand
    raise SetupError(f"cannot find LEAD1's Prolog sources next to {here}")


def _recorded_home() -> str | None:
    """The SWI-Prolog home scripts/setup recorded in the virtual environment."""
    f = Path(sys.prefix) / "lead1-swipl-home"
    if f.is_file():
        home = f.read_text().strip()
        return home or None
    return None


def _swipl_summary() -> str:
    venv_swipl = Path(sys.prefix) / "bin" / "swipl"
    exe = str(venv_swipl) if venv_swipl.exists() else shutil.which("swipl")
    if not exe:
        return "no swipl on PATH"
    try:
        out = subprocess.run([exe, "--version"], capture_output=True, text=True, timeout=10)
        return f"{exe}: {out.stdout.strip() or out.stderr.strip()}"
    except (OSError, subprocess.SubprocessError) as e:  # pragma: no cover - defensive
        return f"{exe} (cannot run: {e})"


def _fix_hint() -> str:
    return (f"LEAD1 needs SWI-Prolog >= {NEEDED} with janus-swi built against it; found "
            f"{_swipl_summary()}. Run `bash scripts/setup`, or put the right swipl first on "
            f"PATH / set SWI_HOME_DIR to its home.")


def _check_home_before_import() -> None:
    """Refuse, with one sentence, a home whose boot file janus cannot load.

    janus aborts the whole process ("incompatible VM-signature") when SWI_HOME_DIR points
    at another version's home; a subprocess probe finds that out without dying. The home
    scripts/setup recorded for this environment needs no probe.
    """
    home = os.environ.get("SWI_HOME_DIR")
    recorded = _recorded_home()
    if home is None and recorded is not None:
        home = os.environ["SWI_HOME_DIR"] = recorded
    if home is not None and home == recorded:
        return                          # the home janus was built against (scripts/setup)
    probe = subprocess.run(
        [sys.executable, "-c", "import janus_swi as j; j.query_once('true')"],
        capture_output=True, text=True, timeout=60, env=os.environ.copy())
    if probe.returncode != 0:
        lines = [ln.strip(" \t[]") for ln in probe.stderr.strip().splitlines() if ln.strip()]
        tail = lines[-1] if lines else f"exit status {probe.returncode}"
        foreign = "SWI_HOME_DIR" in os.environ and os.environ["SWI_HOME_DIR"] != recorded
        fix = ("unset SWI_HOME_DIR or set it to that swipl's home, or run `bash scripts/setup`"
               if foreign else "run `bash scripts/setup`, or put that swipl first on PATH")
        raise SetupError(
            f"janus-swi cannot start SWI-Prolog from the home {home or '(default)'} ({tail}); "
            f"LEAD1 needs SWI-Prolog >= {NEEDED} and the swipl janus was built against, "
            f"found {_swipl_summary()}: {fix}.")


def janus():
    """The initialised ``janus_swi`` module, with LEAD1's Prolog API loaded."""
    global _janus
    if _janus is not None:
        return _janus
    _check_home_before_import()
    try:
        import janus_swi as j
    except ImportError as e:
        raise SetupError(f"janus-swi is not importable ({e}). {_fix_hint()}") from None
    version = j.query_once("current_prolog_flag(version, V)")["V"]
    if version < 90112:
        raise SetupError(f"SWI-Prolog {version} is too old. {_fix_hint()}")
    path = prolog_dir() / API
    try:
        j.consult(str(path))
    except j.PrologError as e:
        raise PrologError(f"loading {path}: {e}") from None
    limit = stack_limit()
    j.query_once("lead1_api:raise_stack_limit(B, _)", {"B": limit})
    _janus = j
    return j


#: the most the Prolog stacks may take, whatever the machine
STACK_LIMIT_MAX = 16 << 30


def stack_limit() -> int:
    """Bytes the Prolog stacks may grow to: ``LEAD1_STACK_LIMIT`` (bytes, or with a
    K, M or G suffix) if set, else a quarter of the machine's memory, between SWI-Prolog's
    default of 1 GB and :data:`STACK_LIMIT_MAX` (a big view's learner index lives there;
    docs/minigrid.md)."""
    text = os.environ.get("LEAD1_STACK_LIMIT", "").strip()
    if text:
        units = {"K": 1 << 10, "M": 1 << 20, "G": 1 << 30}
        scale = units.get(text[-1].upper(), 1)
        digits = text[:-1] if scale > 1 else text
        if not digits.isdigit() or int(digits) == 0:
            raise SetupError(f"LEAD1_STACK_LIMIT: expected a number of bytes (e.g. 4G), "
                             f"got {text!r}")
        return int(digits) * scale
    try:
        memory = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):   # pragma: no cover - not Linux
        return 1 << 30
    return max(1 << 30, min(STACK_LIMIT_MAX, memory // 4))


def query_once(query: str, inputs: dict | None = None) -> dict:
    """Run a constant ``query`` once with ``inputs`` bound; raise PrologError on error.

    Fails loudly: a query that fails (``truth`` false) raises PrologError too, since every
    query LEAD1 makes is meant to succeed deterministically.
    """
    j = janus()
    try:
        result = j.query_once(query, dict(inputs or {}))
    except j.PrologError as e:
        raise PrologError(_message(e)) from None
    if result.get("truth") is not True:
        raise PrologError(f"Prolog query failed: {query}")
    return result


def query_bool(query: str, inputs: dict | None = None) -> bool:
    """Run a constant ``query``; True iff it succeeds. Errors still raise."""
    j = janus()
    try:
        result = j.query_once(query, dict(inputs or {}))
    except j.PrologError as e:
        raise PrologError(_message(e)) from None
    return result.get("truth") is True


def consult(path: str | Path) -> None:
    j = janus()
    try:
        j.consult(str(path))
    except j.PrologError as e:
        raise PrologError(_message(e)) from None


def _message(e: Exception) -> str:
    """Prolog's own message: janus formats the exception term as print_message does."""
    return str(e)
