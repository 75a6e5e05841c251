"""``lead1 rules show`` and ``lead1 rules diff``: a model's trees read as laws."""
from __future__ import annotations

import click


@click.group("rules")
def rules_group():
    """Read learned world models: action definitions, differences."""


@rules_group.command("show")
@click.argument("model_file", metavar="M.pl", type=click.Path(dir_okay=False))
@click.option("--action", default=None, metavar="ACTION",
              help="Only this action, one of the model's (default: all of them).")
def rules_show_cmd(model_file, action):
    """The model's action definitions, readable: a law shared by many cells said once."""
    from lead1.errors import InputError
    from lead1.model.world_model import load_model_file
    from lead1.model.laws import describe_rules

    model = load_model_file(model_file, "lead1_show")
    actions = model.vocabulary.actions
    if action is not None and action not in actions:
        raise InputError(f"option '--action': {action!r} is not an action of the model "
                         f"{model_file} (one of {', '.join(actions)})")
    click.echo(_printable(describe_rules(model, [action] if action else actions,
                                         title=f"{model_file}: ")))


@rules_group.command("diff")
@click.argument("model_a", metavar="A.pl", type=click.Path(dir_okay=False))
@click.argument("model_b", metavar="B.pl", type=click.Path(dir_okay=False))
def rules_diff_cmd(model_a, model_b):
    """What two models agree and differ on, per cell and action (summary line first).

    The actions compared are those of both models; the labels a cell may hold, those of
    either.
    """
    from lead1.errors import InputError
    from lead1.model.world_model import load_model_file
    from lead1.model.laws import diff_rules

    a = load_model_file(model_a, "lead1_diff_a")
    b = load_model_file(model_b, "lead1_diff_b")
    va, vb = a.vocabulary, b.vocabulary
    if va.shape != vb.shape:
        raise InputError(f"{model_b}: a {vb.shape[0]}x{vb.shape[1]} view, but {model_a} is "
                         f"{va.shape[0]}x{va.shape[1]}: the cells do not correspond")
    if va.attributes != vb.attributes:
        raise InputError(f"{model_b}: attributes {list(vb.attributes)}, but {model_a} has "
                         f"{list(va.attributes)}: the cells do not correspond")
    actions = [x for x in va.actions if x in vb.actions]
    labels = list(dict.fromkeys(va.labels + vb.labels))
    click.echo(_printable(diff_rules(a, b, model_a, model_b, labels, actions)))


def _printable(text: str) -> str:
    """Every line of ``text`` safe for a terminal: a label or action from a model file
    may hold escape sequences (retitle, clear the screen); they are shown escaped."""
    from lead1.errors import printable

    return "\n".join(printable(line) for line in text.split("\n"))

