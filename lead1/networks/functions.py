"""A learned network model's trees read as Boolean update functions: ``lead1 rules
show`` (and ``--format bnet``) and ``lead1 rules diff`` on a model learned from a
Boolean network's transitions (docs/networks.md).

A *network model* has no grid, one action and the labels ``0``/``1`` only
(:func:`is_network`): its cells are the network's variables, named by its attributes.
The learner's own reading of each cell's tree restricted to the one action
(:func:`lead1.model.laws.action_laws`, ``lead1_api:action_laws/3``) is the update
function; nothing here learns or restricts. A tree is read as the disjunction of its paths to ``1``
(a copy leaf of variable J is a path that ends in "J is 1"), then written as a smallest
sum of products over the variables the tree tests (:func:`minimal_dnf`; the same
function, shorter to read), with the tree's size beside it. A region where the tree has
no prediction stays one: a ``.bnet`` file cannot say it, so :func:`network_bnet`
refuses such a model.
"""
from __future__ import annotations

from itertools import product
from typing import Sequence

import numpy as np

from lead1.errors import InputError
from lead1.model.laws import NONE, action_laws
from lead1.model.vocabulary import Vocabulary
from lead1.networks.bnet import LABELS, bnet_text, evaluate, expression_text, variables_of

#: the most variables a function's truth table is enumerated over (2^this rows)
MAX_SUPPORT = 20


def is_network(vocab: Vocabulary) -> bool:
    """Whether a model over ``vocab`` is a Boolean network's: no grid, one action, the
    labels 0 and 1 only."""
    return (vocab.grid_cells == 0 and len(vocab.actions) == 1
            and set(vocab.labels) <= set(LABELS))


def cell_function(law) -> tuple:
    """One cell's tree restricted to the action (the learner's absolute form, 1-based
    cells) with 0-based variables: ``("class", "0"|"1")``, ``("copy", i)``, ``("split",
    i, ((v, t), ...), other)`` or ``("none",)``."""
    def zero_based(t):
        if t[0] == "copy":
            return ("copy", t[1] - 1)
        if t[0] == "split":
            return ("split", t[1] - 1, tuple((v, zero_based(s)) for v, s in t[2]),
                    zero_based(t[3]))
        return t
    return zero_based(law)


def tree_support(t) -> set[int]:
    """The variables a restricted tree tests or copies."""
    if t[0] == "copy":
        return {t[1]}
    if t[0] == "split":
        acc = {t[1]}
        for _, s in t[2]:
            acc |= tree_support(s)
        return acc | tree_support(t[3])
    return set()


def tree_eval(t, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(value, known)`` of a restricted tree on every row of ``states`` (bool): known
    False where the tree has no prediction."""
    n = len(states)
    if t[0] == "class":
        return np.full(n, t[1] == "1"), np.ones(n, dtype=bool)
    if t[0] == "copy":
        return states[:, t[1]].copy(), np.ones(n, dtype=bool)
    if t == NONE:
        return np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    _, j, branches, other = t
    value, known = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    rest = np.ones(n, dtype=bool)
    for v, sub in branches:
        mask = states[:, j] == (v == "1")
        rest &= ~mask
        if mask.any():
            sv, sk = tree_eval(sub, states[mask])
            value[mask], known[mask] = sv, sk
    if rest.any():
        sv, sk = tree_eval(other, states[rest])
        value[rest], known[rest] = sv, sk
    return value, known


def tree_size(t) -> tuple[int, int]:
    """(depth, leaves) of a restricted tree."""
    if t[0] != "split":
        return 0, 1
    subs = [tree_size(s) for _, s in t[2]] + [tree_size(t[3])]
    return 1 + max(d for d, _ in subs), sum(k for _, k in subs)


def _table(t, support: Sequence[int], n: int):
    """The tree's truth table over ``support`` (the other variables 0): (value, known)
    per assignment, in binary counting order of ``support``."""
    k = len(support)
    rows = np.array(list(product((False, True), repeat=k)), dtype=bool).reshape(1 << k, k)
    states = np.zeros((len(rows), n), dtype=bool)
    states[:, list(support)] = rows
    return rows, tree_eval(t, states)


def minimal_dnf(t, n: int):
    """A smallest sum of products equal to restricted tree ``t`` where it predicts, as an
    expression tree (lead1.networks.bnet); None if ``t`` has a region of no prediction
    or tests more than MAX_SUPPORT variables (then :func:`path_dnf` reads it)."""
    support = sorted(tree_support(t))
    if len(support) > MAX_SUPPORT:
        return None
    rows, (value, known) = _table(t, support, n)
    if not known.all():
        return None
    ones = [tuple(int(b) for b in r) for r, v in zip(rows, value) if v]
    if not ones:
        return ("const", False)
    if len(ones) == len(rows):
        return ("const", True)
    primes = _prime_implicants(ones)
    cover = _cover(primes, ones)
    cubes = []
    for cube in sorted(cover, key=lambda c: [(x == "-", x) for x in c]):
        lits = [("var", support[i]) if x == 1 else ("not", ("var", support[i]))
                for i, x in enumerate(cube) if x != "-"]
        cubes.append(lits[0] if len(lits) == 1 else ("and", tuple(lits)))
    return cubes[0] if len(cubes) == 1 else ("or", tuple(cubes))


def _prime_implicants(ones):
    """Quine-McCluskey: the prime implicants of the minterms ``ones`` (tuples of 0/1;
    a cube has '-' where it does not care)."""
    current = set(ones)
    primes = set()
    while current:
        merged, used = set(), set()
        cubes = sorted(current, key=str)
        for i, a in enumerate(cubes):
            for b in cubes[i + 1:]:
                diff = [k for k in range(len(a)) if a[k] != b[k]]
                if len(diff) == 1 and "-" not in (a[diff[0]], b[diff[0]]):
                    c = list(a)
                    c[diff[0]] = "-"
                    merged.add(tuple(c))
                    used.update((a, b))
        primes |= current - used
        current = merged
    return primes


def _covers(cube, m) -> bool:
    return all(c == "-" or c == x for c, x in zip(cube, m))


def _cover(primes, ones):
    """Essential primes, then greedily the prime covering most minterms left."""
    left = set(ones)
    chosen = []
    for m in ones:
        covering = [p for p in primes if _covers(p, m)]
        if len(covering) == 1 and covering[0] not in chosen:
            chosen.append(covering[0])
    for p in chosen:
        left -= {m for m in left if _covers(p, m)}
    while left:
        best = max(sorted(primes, key=str), key=lambda p: (sum(_covers(p, m) for m in left),
                                                          sum(c == "-" for c in p)))
        chosen.append(best)
        left -= {m for m in left if _covers(best, m)}
    return chosen


def path_dnf(t):
    """The tree's paths to 1 as a sum of products, and whether it has a region of no
    prediction."""
    cubes, unknown = [], [False]

    def go(t, lits):
        if t[0] == "class":
            if t[1] == "1":
                cubes.append(tuple(lits))
        elif t[0] == "copy":
            if ("not", ("var", t[1])) not in lits:
                cubes.append(tuple(lits) + ((("var", t[1]),) if ("var", t[1]) not in lits else ()))
        elif t == NONE:
            unknown[0] = True
        else:
            _, j, branches, other = t
            seen = set()
            for v, sub in branches:
                seen.add(v)
                go(sub, lits + [("var", j) if v == "1" else ("not", ("var", j))])
            rest = [v for v in LABELS if v not in seen]
            if len(rest) == 1:
                v = rest[0]
                go(other, lits + [("var", j) if v == "1" else ("not", ("var", j))])
    go(t, [])
    terms = [("const", True) if not c else c[0] if len(c) == 1 else ("and", c) for c in cubes]
    expr = ("const", False) if not terms else terms[0] if len(terms) == 1 else ("or", tuple(terms))
    return expr, unknown[0]


def network_functions(model) -> list[dict]:
    """Per variable of a network model (a WorldModel; the model's order): ``name``,
    ``tree`` (restricted, 0-based), ``function`` (an expression tree, None where the
    tree has a region of no prediction), ``depth`` and ``leaves`` of the tree,
    ``learned`` (False: no tree)."""
    vocab = model.vocabulary
    n = len(vocab.attributes)
    laws = action_laws(model, vocab.actions[0])
    have = set(model.trees())
    out = []
    for i, name in enumerate(vocab.attributes):
        law = laws.get(i + 1)
        t = NONE if law is None else cell_function(law.absolute)
        depth, leaves = tree_size(t)
        f = minimal_dnf(t, n)
        if f is None:
            f, unknown = path_dnf(t)
            f = None if unknown else f
        out.append({"name": name, "tree": t, "function": f, "depth": depth,
                    "leaves": leaves, "learned": i + 1 in have})
    return out


def _assignment_text(t, names, known_only: bool = True) -> str:
    """Where a tree has no prediction, as conditions (its paths to such a leaf)."""
    paths = []

    def go(t, conds):
        if t == NONE:
            paths.append(" & ".join(conds) or "always")
        elif t[0] == "split":
            _, j, branches, other = t
            seen = set()
            for v, sub in branches:
                seen.add(v)
                go(sub, conds + [names[j] if v == "1" else "!" + names[j]])
            rest = [v for v in LABELS if v not in seen]
            if len(rest) == 1:
                go(other, conds + [names[j] if rest[0] == "1" else "!" + names[j]])
    go(t, [])
    return " | ".join(paths)


def describe_network(model, title: str = "") -> str:
    """``lead1 rules show`` of a network model: one update function a variable."""
    vocab = model.vocabulary
    names = vocab.attributes
    fs = network_functions(model)
    have = sum(f["learned"] for f in fs)
    out = [f"{title}a Boolean network of {len(names)} variables, updated synchronously "
           f"(action {vocab.actions[0]}); {have} of {len(names)} have a learned function",
           "each line: the variable's next value, from the tree learned for it (its depth "
           "and leaves)"]
    width = max(len(n) for n in names)
    for f in fs:
        head = f"  {f['name']:<{width}} ="
        if not f["learned"]:
            out.append(f"{head} ? (no tree: no prediction)")
        elif f["function"] is None:
            known, _ = path_dnf(f["tree"])
            out.append(f"{head} {expression_text(known, names)}  (depth {f['depth']}, "
                       f"{f['leaves']} leaves; no prediction where "
                       f"{_assignment_text(f['tree'], names)})")
        else:
            out.append(f"{head} {expression_text(f['function'], names)}  "
                       f"(depth {f['depth']}, {f['leaves']} leaves)")
    return "\n".join(out)


def network_bnet(model, source: str = "") -> str:
    """The learned network as a ``.bnet`` file (PyBoolNet's format); InputError naming
    the variables without a total function (no tree, or a region of no prediction)."""
    vocab = model.vocabulary
    fs = network_functions(model)
    partial = [f["name"] for f in fs if f["function"] is None]
    if partial:
        raise InputError(f"{source}: no update function for {', '.join(partial)} on every "
                         f"state (no tree, or no prediction somewhere): a .bnet file needs "
                         f"one; learn with --max-depth auto from more transitions")
    header = (f"learned by LEAD1 from {source}: one decision tree a variable, read as a "
              f"sum of products")
    return bnet_text(vocab.attributes, [f["function"] for f in fs], header)


def functions_equal(f, g, n: int) -> bool | None:
    """Whether expression trees ``f`` and ``g`` over n variables agree on all 2^n
    states (enumerated over the variables they mention); None when those are more
    than MAX_SUPPORT."""
    support = sorted(variables_of(f) | variables_of(g))
    if len(support) > MAX_SUPPORT:
        return None
    k = len(support)
    rows = np.array(list(product((False, True), repeat=k)), dtype=bool).reshape(1 << k, k)
    states = np.zeros((len(rows), n), dtype=bool)
    states[:, support] = rows
    return bool((evaluate(f, states) == evaluate(g, states)).all())


def _first_difference(f, g, names) -> str:
    support = sorted(variables_of(f) | variables_of(g))
    k, n = len(support), len(names)
    for row in product((False, True), repeat=k):
        state = np.zeros((1, n), dtype=bool)
        state[0, support] = row
        a, b = evaluate(f, state)[0], evaluate(g, state)[0]
        if a != b:
            where = ", ".join(f"{names[j]}={int(v)}" for j, v in zip(support, row)) or "always"
            return f"at {where}: {int(a)} vs {int(b)}"
    return ""


def diff_networks(model_a, model_b, name_a: str, name_b: str) -> str:
    """``lead1 rules diff`` of two network models over the same variables: per
    variable, identical or different functions (and a state where they differ)."""
    names = model_a.vocabulary.attributes
    fa, fb = network_functions(model_a), network_functions(model_b)
    same, diff = [], []
    for a, b in zip(fa, fb):
        if a["function"] is None or b["function"] is None:
            if a["tree"] == b["tree"]:
                same.append(a["name"])
            else:
                diff.append((a, b, "one has no prediction somewhere"))
            continue
        eq = functions_equal(a["function"], b["function"], len(names))
        if eq:
            same.append(a["name"])
        else:
            diff.append((a, b, _first_difference(a["function"], b["function"], names)
                         if eq is False else "too many inputs to compare"))
    out = [f"{name_a} vs {name_b}: {len(names)} update functions: {len(same)} identical, "
           f"{len(diff)} different"]
    for a, b, why in diff:
        def text(f):
            if f["function"] is not None:
                return expression_text(f["function"], names)
            return "? (no tree)" if not f["learned"] else \
                expression_text(path_dnf(f["tree"])[0], names) + " (partial)"
        out.append(f"  {a['name']}: {name_a} {a['name']} = {text(a)}; "
                   f"{name_b} {b['name']} = {text(b)}; {why}")
    if same:
        out.append(f"  identical: {', '.join(same)}")
    return "\n".join(out)
