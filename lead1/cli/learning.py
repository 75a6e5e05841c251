"""``lead1 learn`` and ``lead1 predict``: a world model from a transitions file, and
its predictions scored on another."""
from __future__ import annotations

from pathlib import Path

import click

from lead1.model.orders import SEARCHES


class _DepthType(click.ParamType):
    """--max-depth: an integer >= 0 or ``auto``."""

    name = "N|auto"

    def convert(self, value, param, ctx):
        if value == "auto" or isinstance(value, int):
            return value
        try:
            depth = int(value)
        except (TypeError, ValueError):
            depth = -1
        if depth < 0:
            self.fail(f"{value!r} is neither an integer >= 0 nor 'auto'", param, ctx)
        return depth


@click.command("learn")
@click.argument("transitions", type=click.Path(dir_okay=False))
@click.option("--out", required=True, type=click.Path(dir_okay=False),
              help="Model file to write (plain Prolog).")
@click.option("--max-depth", type=_DepthType(), default=None,
              help="MaxDepth: most tests on a root-to-leaf path; 'auto': each cell's "
                   "smallest depth with a consistent tree (default: 3; auto for a "
                   "Boolean network's transitions, which have no grid).")
@click.option("--search", type=click.Choice(SEARCHES),
              default="paper", show_default=True,
              help="Search order (docs/reconstruction.md#the-learner; shallowest_plain: "
                   "shallowest without the frame rule; relative: shallowest for a few "
                   "cells, their shared law for the rest).")
@click.option("--node-budget", type=click.IntRange(min=1), default=None,
              help="Most node expansions per tree (default: no limit).")
@click.option("--time-limit", type=click.FloatRange(min=0, min_open=True), default=None,
              help="Seconds per tree (default: no limit).")
@click.option("--wraps/--no-wraps", default=None,
              help="Whether the view wraps around its edges (default: it does for the "
                   "paper's labels and actions, not otherwise).")
def learn_cmd(transitions, out, max_depth, search, node_budget, time_limit, wraps):
    """Learn a world model from recorded transitions (JSON Lines) and write it.

    The model's vocabulary (actions, labels, attributes) is the file's.
    """
    import math

    from lead1.errors import InputError
    from lead1.model.world_model import WorldModel, model_outputs
    from lead1.model.laws import cell_ranges
    from lead1.model.transitions import file_vocabulary, read_transitions
    from lead1.outputs import check_files

    if time_limit is not None and math.isinf(time_limit):
        time_limit = None               # inf seconds: no limit, as without the option
    elif time_limit is not None and math.isnan(time_limit):
        raise InputError("--time-limit: nan is not a number of seconds")
    outputs = model_outputs(out, "--out")
    check_files({"T.jsonl": transitions}, outputs)
    ts = read_transitions(transitions)
    vocab = file_vocabulary(ts, wraps)
    if max_depth is None:   # a network's functions have as many inputs as they need
        max_depth = "auto" if vocab.grid_cells == 0 else 3
    h, w = vocab.shape
    n = vocab.size
    k = len(vocab.attributes)
    attrs = f"{k} attribute{'s' if k > 1 else ''}"
    # a network's transitions have attributes alone: no grid, not a "0x0 view"
    view = f"no grid, {attrs}" if vocab.grid_cells == 0 else f"{h}x{w} view" + (f" and {attrs}" if k else "")
    click.echo(f"lead1 learn: {len(ts)} transitions, {view}, "
               f"{len(vocab.actions)} actions, {len(vocab.labels)} labels, from {transitions}",
               err=True)
    model = WorldModel("lead1_learn", vocab, max_depth=max_depth, search=search,
                       node_budget=node_budget, time_limit=time_limit)
    distinct = model.add_many((t.percept, t.action, t.next) for t in ts)
    click.echo(f"lead1 learn: {distinct} distinct instances; building {n} trees "
               f"(max depth {max_depth}, search {search}) ...", err=True)
    model.learn()
    st = model.stats()
    ls = st["learner"]
    click.echo(f"lead1 learn: built {st['trees']} of {n} trees in "
               f"{model.last_learn_seconds:.2f} s ({ls.get('nodes', 0)} nodes expanded, "
               f"{ls.get('cache_hits', 0)} cache hits)", err=True)
    failed, exhausted = ls.get("failed", []), ls.get("exhausted", [])
    if failed:
        click.echo(f"lead1 learn: no consistent tree within depth {max_depth} for "
                   f"{len(failed)} cells ({cell_ranges(failed)}): they predict nothing", err=True)
    if exhausted:
        click.echo(f"lead1 learn: the search budget ran out for {len(exhausted)} cells "
                   f"({cell_ranges(exhausted)}): they keep no tree and predict nothing", err=True)
    unproven = ls.get("unproven", [])
    if unproven:
        click.echo(f"lead1 learn: the search budget ran out before the smallest depth was "
                   f"proved for {len(unproven)} cells ({cell_ranges(unproven)}): they keep "
                   f"a consistent tree (the search's, or a greedy one), which may be deeper than "
                   f"needed", err=True)
    model.save_files(out)
    exp = [p for k, p in outputs.items() if k != "--out"]
    click.echo(f"lead1 learn: wrote {out}"
               + (f" (and its experience, {Path(exp[0]).name})" if exp else ""), err=True)


@click.command("predict")
@click.argument("model_file", metavar="M.pl", type=click.Path(dir_okay=False))
@click.argument("transitions", metavar="T.jsonl", type=click.Path(dir_okay=False))
@click.option("--out", type=click.Path(dir_okay=False), default=None,
              help="Write the predictions here (default: stdout).")
def predict_cmd(model_file, transitions, out):
    """Predict the next percept of every transition: one {"next": [...]} line each.

    Cells without a prediction are null. If the file has "next", the accuracy goes to
    stderr. Input whose labels, actions or attributes are not the model's is refused.
    """
    import json

    from lead1.model.evaluate import predict_transitions
    from lead1.model.world_model import check_transitions, load_model_file
    from lead1.outputs import check_files, write_lines
    from lead1.model.transitions import read_transitions

    from lead1.model.world_model import experience_path

    # the model's experience file is its own: `run --model-in M.pl` reads it next
    check_files({"M.pl": model_file, "T.jsonl": transitions,
                 "the experience file of M.pl": experience_path(model_file)}, {"--out": out})
    model = load_model_file(model_file, "lead1_predict")
    ts = read_transitions(transitions, require_next=False)
    if ts[0].shape != model.shape:
        # a model whose laws are relative to the agent and the cell predicts any view size
        from lead1.errors import InputError, where

        old = model.shape
        try:
            model.resize(ts[0].shape)
        except InputError as e:
            raise InputError(f"{where(transitions, ts[0].line, 'shape')}: {list(ts[0].shape)}, "
                             f"but the model {model_file} is for a {old[0]}x{old[1]} view "
                             f"and {e}") from None
        click.echo(f"lead1 predict: the {old[0]}x{old[1]} model's relative law stated for "
                   f"{ts[0].shape[0]}x{ts[0].shape[1]} views", err=True)
    check_transitions(ts, transitions, model.vocabulary, model_file)
    predictions, score = predict_transitions(model, ts)
    lines = [json.dumps({"next": pred}) for pred in predictions]
    if out:
        write_lines(out, lines)
    else:
        for line in lines:
            click.echo(line)
    if score is not None:
        click.echo(f"lead1 predict: {score.text()}", err=True)
