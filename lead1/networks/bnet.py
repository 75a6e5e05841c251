"""Boolean networks: PyBoolNet's ``.bnet`` and BooleNet's ``.net`` files, read and
checked, and their synchronous transitions (docs/networks.md).

A :class:`Network` is its variables' names, in the file's order, and one update function
per variable, an expression tree over the variables::

    ("const", b) | ("var", i) | ("not", e) | ("and", (e, ...)) | ("or", (e, ...))

``.bnet`` (PyBoolNet)::

    targets, factors          # an optional header line; '#' starts a comment
    CycD,    CycD
    Rb,      !CycE & !CycD | p27 & !CycD

one ``name, expression`` line per variable, with ``!`` (not) binding tighter than ``&``
(and), then ``|`` (or), parentheses, and the constants ``0`` and ``1``.

``.net`` (BooleNet, Dubrova's format)::

    .v 3                      # how many variables
    # 1 = Start               # optional names, one comment "k = name" each
    .n 2 2 1 3                # variable 2 has 2 regulators, variables 1 and 3;
    1- 1                      # then rows: a pattern over the regulators (0, 1, -)
    01 1                      # and the value it gives; the other patterns give the
                              # opposite (a blank line ends the rows)

A ``.net`` file's names are its comments' labels made identifiers (``Cdc2/Cdc13*`` is
``Cdc2_Cdc13_``), ``v<k>`` where a variable has none. Every reader error is one
:class:`~lead1.errors.InputError` naming the file and line.

:func:`network_transitions` gives the network's synchronous transitions (every variable
updated at once) as transitions-file lines: no grid (shape ``[0, 0]``), one attribute
per variable named as in the file, labels ``0`` and ``1``, the one action ``step``.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Iterator, Sequence

import numpy as np

from lead1.errors import InputError, where
from lead1.inputs import read_text

#: the one action of a network's transitions: a synchronous step
STEP = "step"
#: a variable's two values, as labels
LABELS = ("0", "1")
_NAME = re.compile(r"[A-Za-z0-9_]+")


@dataclass(frozen=True)
class Network:
    """A Boolean network: ``names`` in the file's order, ``functions[i]`` the update
    function of variable i (an expression tree, see the module), ``lines[i]`` the line
    of the file that defines it (0 where there is none)."""

    names: tuple[str, ...]
    functions: tuple
    lines: tuple[int, ...] = ()

    @property
    def size(self) -> int:
        return len(self.names)

    def step(self, states: np.ndarray) -> np.ndarray:
        """The synchronous successors of ``states`` (a bool array, one row a state)."""
        states = np.asarray(states, dtype=bool)
        return np.stack([evaluate(f, states) for f in self.functions], axis=1)

    def regulators(self, i: int) -> list[int]:
        """The variables function i mentions, in index order."""
        return sorted(variables_of(self.functions[i]))


def read_network(path: str | Path) -> Network:
    """The network in ``path``: ``.net`` read as BooleNet's format, anything else as
    PyBoolNet's ``.bnet``. Raises InputError naming the file and line."""
    path = Path(path)
    text = read_text(path, "network")
    if path.suffix == ".net":
        return parse_net(text, path)
    return parse_bnet(text, path)


# --- .bnet ------------------------------------------------------------------------------

def parse_bnet(text: str, path="<bnet>") -> Network:
    """A ``.bnet`` text as a Network (module docstring)."""
    rows: list[tuple[int, str, str]] = []
    for no, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        if "," not in line:
            raise InputError(f"{where(path, no)}: expected 'name, expression', got {line!r}")
        name, expr = (s.strip() for s in line.split(",", 1))
        if name == "targets" and expr == "factors" and not rows:
            continue
        if not _NAME.fullmatch(name) or name in ("0", "1"):
            raise InputError(f"{where(path, no)}: {name!r} is not a variable name "
                             f"(letters, digits and _)")
        for old_no, old, _ in rows:
            if old == name:
                raise InputError(f"{where(path, no)}: a second function for {name} "
                                 f"(the first is on line {old_no})")
        rows.append((no, name, expr))
    if not rows:
        raise InputError(f"{path}: no 'name, expression' line: not a Boolean network")
    names = tuple(name for _, name, _ in rows)
    index = {n: i for i, n in enumerate(names)}
    functions = tuple(_Parser(expr, index, path, no).parse() for no, _, expr in rows)
    return Network(names, functions, tuple(no for no, _, _ in rows))


class _Parser:
    """Recursive descent over ``expr := term ('|' term)*``, ``term := factor ('&'
    factor)*``, ``factor := '!' factor | '(' expr ')' | name | 0 | 1``."""

    def __init__(self, text: str, index: dict, path, no: int):
        self.tokens = re.findall(r"[A-Za-z0-9_]+|[!&|()]|\S", text)
        self.pos, self.index, self.path, self.no, self.text = 0, index, path, no, text

    def fail(self, what: str):
        raise InputError(f"{where(self.path, self.no)}: {what} in {self.text.strip()!r}")

    def peek(self):
        return self.tokens[self.pos] if self.pos < len(self.tokens) else None

    def take(self):
        tok = self.peek()
        self.pos += 1
        return tok

    def parse(self):
        if not self.tokens:
            self.fail("an empty expression")
        e = self.expr()
        if self.peek() is not None:
            self.fail(f"unexpected {self.peek()!r}")
        return e

    def expr(self):
        terms = [self.term()]
        while self.peek() == "|":
            self.take()
            terms.append(self.term())
        return terms[0] if len(terms) == 1 else ("or", tuple(terms))

    def term(self):
        factors = [self.factor()]
        while self.peek() == "&":
            self.take()
            factors.append(self.factor())
        return factors[0] if len(factors) == 1 else ("and", tuple(factors))

    def factor(self):
        tok = self.take()
        if tok is None:
            self.fail("the expression ends too early")
        if tok == "!":
            return ("not", self.factor())
        if tok == "(":
            e = self.expr()
            if self.take() != ")":
                self.fail("a '(' without its ')'")
            return e
        if tok in ("0", "1"):
            return ("const", tok == "1")
        if _NAME.fullmatch(tok):
            if tok not in self.index:
                self.fail(f"{tok!r} is no variable of the network (every variable needs "
                          f"its own line)")
            return ("var", self.index[tok])
        self.fail(f"unexpected {tok!r}")


# --- .net -------------------------------------------------------------------------------

def parse_net(text: str, path="<net>") -> Network:
    """A BooleNet ``.net`` text as a Network (module docstring)."""
    lines = text.splitlines()
    n = None
    labels: dict[int, str] = {}
    defs: dict[int, tuple[int, list[int], list[tuple[int, str, str]]]] = {}
    current = None
    for no, raw in enumerate(lines, start=1):
        line = raw.strip()
        if line.startswith("#"):
            m = re.fullmatch(r"#\s*(\d+)\s*=\s*(.+?)\s*", line)
            if m and int(m.group(1)) not in labels:
                labels[int(m.group(1))] = m.group(2)
            continue
        if not line:
            current = None
            continue
        tokens = line.split()
        if tokens[0] == ".v":
            if n is not None:
                raise InputError(f"{where(path, no)}: a second '.v' line")
            if len(tokens) != 2 or not tokens[1].isdigit() or int(tokens[1]) < 1:
                raise InputError(f"{where(path, no)}: expected '.v N' (N >= 1 variables)")
            n = int(tokens[1])
        elif tokens[0] == ".n":
            if n is None:
                raise InputError(f"{where(path, no)}: '.n' before the '.v N' line")
            if len(tokens) < 3 or not all(t.isdigit() for t in tokens[1:]):
                raise InputError(f"{where(path, no)}: expected '.n node k r1 ... rk'")
            node, k, regs = int(tokens[1]), int(tokens[2]), [int(t) for t in tokens[3:]]
            if not 1 <= node <= n:
                raise InputError(f"{where(path, no)}: node {node} is not one of 1..{n}")
            if node in defs:
                raise InputError(f"{where(path, no)}: a second '.n' for node {node} "
                                 f"(the first is on line {defs[node][0]})")
            if len(regs) != k:
                raise InputError(f"{where(path, no)}: {k} regulators announced, "
                                 f"{len(regs)} listed")
            for r in regs:
                if not 1 <= r <= n:
                    raise InputError(f"{where(path, no)}: regulator {r} is not one of 1..{n}")
            defs[node] = (no, regs, [])
            current = node
        elif current is not None:
            no0, regs, rows = defs[current]
            if len(tokens) != 2 or len(tokens[0]) != len(regs) \
                    or not set(tokens[0]) <= set("01-") or tokens[1] not in ("0", "1"):
                if not regs and tokens in (["0"], ["1"]):   # a constant: no pattern
                    tokens = ["", tokens[0]]
                else:
                    raise InputError(f"{where(path, no)}: expected a row of {len(regs)} "
                                     f"of 0/1/- and the value 0 or 1, got {line!r}")
            rows.append((no, tokens[0], tokens[1]))
        else:
            raise InputError(f"{where(path, no)}: expected '.v', '.n' or a row after "
                             f"'.n', got {line!r}")
    if n is None:
        raise InputError(f"{path}: no '.v N' line: not a BooleNet network")
    missing = [k for k in range(1, n + 1) if k not in defs]
    if missing:
        raise InputError(f"{path}: no '.n' line for node{'s' if len(missing) > 1 else ''} "
                         f"{', '.join(map(str, missing))} of 1..{n}")
    names = _net_names(labels, n)
    functions = []
    for k in range(1, n + 1):
        no0, regs, rows = defs[k]
        outs = {out for _, _, out in rows}
        if len(outs) > 1:
            raise InputError(f"{where(path, rows[0][0])}: node {k}'s rows give both 0 and 1 "
                             f"(BooleNet lists the patterns of one value)")
        value = outs.pop() if outs else "1"
        cubes = []
        for _, pattern, _ in rows:
            lits = [("var", r - 1) if c == "1" else ("not", ("var", r - 1))
                    for r, c in zip(regs, pattern) if c != "-"]
            cubes.append(("const", True) if not lits else
                         lits[0] if len(lits) == 1 else ("and", tuple(lits)))
        f = ("const", False) if not cubes else cubes[0] if len(cubes) == 1 \
            else ("or", tuple(cubes))
        functions.append(f if value == "1" else ("not", f))
    return Network(names, tuple(functions), tuple(defs[k][0] for k in range(1, n + 1)))


def _net_names(labels: dict[int, str], n: int) -> tuple[str, ...]:
    """Identifiers for nodes 1..n from their comment labels (``v<k>`` without one)."""
    names: list[str] = []
    for k in range(1, n + 1):
        name = re.sub(r"[^A-Za-z0-9_]", "_", labels.get(k, "")) or f"v{k}"
        if not name[0].isalpha():
            name = "v" + name
        if name in names:
            name = f"{name}_{k}"
        names.append(name)
    return tuple(names)


# --- functions --------------------------------------------------------------------------

def evaluate(f, states: np.ndarray) -> np.ndarray:
    """Expression tree ``f`` on every row of ``states`` (bool, one column a variable)."""
    kind = f[0]
    if kind == "var":
        return states[:, f[1]]
    if kind == "const":
        return np.full(len(states), f[1], dtype=bool)
    if kind == "not":
        return ~evaluate(f[1], states)
    parts = [evaluate(g, states) for g in f[1]]
    op = np.logical_and if kind == "and" else np.logical_or
    return op.reduce(parts)


def variables_of(f, acc: set | None = None) -> set:
    """The variable indices expression tree ``f`` mentions."""
    acc = set() if acc is None else acc
    if f[0] == "var":
        acc.add(f[1])
    elif f[0] == "not":
        variables_of(f[1], acc)
    elif f[0] in ("and", "or"):
        for g in f[1]:
            variables_of(g, acc)
    return acc


def expression_text(f, names: Sequence[str]) -> str:
    """Expression tree ``f`` in ``.bnet`` syntax."""
    def go(f, parent):
        kind = f[0]
        if kind == "var":
            return names[f[1]]
        if kind == "const":
            return "1" if f[1] else "0"
        if kind == "not":
            inner = go(f[1], "not")
            return "!" + inner
        sep = " & " if kind == "and" else " | "
        s = sep.join(go(g, kind) for g in f[1])
        # '!' binds tightest, then '&', then '|': brackets where a looser one is inside
        return f"({s})" if parent == "not" or (parent == "and" and kind == "or") else s
    return go(f, None)


def bnet_text(names: Sequence[str], functions: Sequence, header: str = "") -> str:
    """A ``.bnet`` file: ``header`` comment lines, then one ``name, function`` a line."""
    width = max(len(n) for n in names) + 1
    out = [f"# {line}".rstrip() for line in header.splitlines()]
    out.append("targets, factors")
    out.extend(f"{(name + ','):<{width}} {expression_text(f, names)}"
               for name, f in zip(names, functions))
    return "\n".join(out) + "\n"


# --- transitions ------------------------------------------------------------------------

def all_states(n: int) -> np.ndarray:
    """Every state of n variables, in binary counting order (the first variable the most
    significant bit), as a bool array of 2^n rows."""
    if n > 24:
        raise InputError(f"2^{n} states are too many to list; sample them (--states N)")
    idx = np.arange(1 << n, dtype=np.int64)
    return ((idx[:, None] >> np.arange(n - 1, -1, -1)) & 1).astype(bool)


def sample_states(n: int, count: int, seed: int) -> np.ndarray:
    """``count`` distinct states of n variables drawn uniformly with ``numpy``'s
    generator seeded ``seed``, in the order drawn."""
    if n < 63 and count > (1 << n):
        raise InputError(f"--states {count}: the network has only 2^{n} = {1 << n} states")
    rng = np.random.default_rng(seed)
    seen: dict[bytes, None] = {}
    rows = []
    while len(rows) < count:
        batch = rng.integers(0, 2, size=(max(count - len(rows), 16), n), dtype=np.uint8)
        for row in batch:
            key = row.tobytes()
            if key not in seen:
                seen[key] = None
                rows.append(row)
                if len(rows) == count:
                    break
    return np.array(rows, dtype=bool).reshape(count, n)


def state_labels(states: np.ndarray) -> list[list[str]]:
    """Bool rows as lists of the labels ``0``/``1``."""
    table = np.array(LABELS)
    return table[np.asarray(states, dtype=np.int8)].tolist()


def network_transitions(net: Network, states: np.ndarray) -> Iterator[str]:
    """The transitions-file lines (docs/formats.md) of one synchronous step from each of
    ``states``: no grid, one attribute per variable, the action ``step``."""
    import json

    head = json.dumps({"shape": [0, 0], "attributes": list(net.names)})[:-1]
    nexts = net.step(states)
    for p, q in zip(state_labels(states), state_labels(nexts)):
        yield f'{head}, "percept": {json.dumps(p)}, "action": "{STEP}", "next": {json.dumps(q)}}}'
