"""Exceptions that carry one clear, user-facing message to the CLI.

Nothing below the CLI prints or exits: modules raise these, and ``lead1.cli`` turns them
into a single line on stderr and a non-zero exit.
"""


class Lead1Error(Exception):
    """Base class: the message is what the user sees."""


class InputError(Lead1Error):
    """Bad input: a task file, transitions line, model file or parameter.

    Build the message with :func:`where` so it names the file and the line or field.
    """


class PrologError(Lead1Error):
    """An error raised inside Prolog, with Prolog's own message."""


class OutputError(Lead1Error):
    """A file cannot be written: the message names the path and the system's reason."""


class SetupError(Lead1Error):
    """The environment cannot run LEAD1 (e.g. no compatible SWI-Prolog)."""


def json_reason(e) -> str:
    """A json.JSONDecodeError as ``what at column N`` (its message may end in "at":
    "Unterminated string starting at")."""
    msg = e.msg[:-3] if e.msg.endswith(" at") else e.msg
    return f"{msg} at column {e.colno}"


def where(path, line=None, field=None) -> str:
    """``file:line`` or ``file: field 'x'`` prefix for an error message."""
    s = str(path)
    if line is not None:
        s += f":{line}"
    if field is not None:
        s += f": field '{field}'"
    return s


def printable(text, limit: int | None = None) -> str:
    """``text`` safe to show on a terminal, on one line: control characters (an escape
    sequence could retitle or clear the terminal), DEL, line breaks and lone surrogates
    written as ``\\x1b``, ``\\u2028`` escapes; cut to ``limit`` characters (with its
    length said) when longer."""
    s = str(text)
    out = []
    for ch in s:
        o = ord(ch)
        if o < 0x20 or 0x7F <= o < 0xA0 or o in (0x2028, 0x2029) or 0xD800 <= o < 0xE000:
            out.append(f"\\x{o:02x}" if o < 0x100 else f"\\u{o:04x}")
        else:
            out.append(ch)
    s = "".join(out)
    if limit is not None and len(s) > limit:
        s = f"{s[:limit]}... ({len(text)} characters)"
    return s
