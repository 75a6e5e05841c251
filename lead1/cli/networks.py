"""``lead1 bnet``: a Boolean network's synchronous transitions, as a transitions file
(docs/networks.md)."""
from __future__ import annotations

import click


@click.command("bnet")
@click.argument("network", metavar="FILE", type=click.Path(dir_okay=False))
@click.option("--out", required=True, type=click.Path(dir_okay=False),
              help="Transitions file to write (JSON Lines).")
@click.option("--states", type=click.IntRange(min=1), default=None,
              help="A sample of this many distinct states (default: all 2^n).")
@click.option("--seed", type=int, default=0, show_default=True,
              help="Seed of the state sample (with --states).")
def bnet_cmd(network, out, states, seed):
    """Write the synchronous transitions of a Boolean network (PyBoolNet .bnet or
    BooleNet .net): one line per state, one attribute per variable, labels 0 and 1,
    the action `step`."""
    from lead1.networks.bnet import all_states, network_transitions, read_network, sample_states
    from lead1.outputs import check_files, write_lines

    check_files({"FILE": network}, {"--out": out})
    net = read_network(network)
    chosen = all_states(net.size) if states is None else sample_states(net.size, states, seed)
    write_lines(out, network_transitions(net, chosen))
    how = (f"all {len(chosen)} states" if states is None
           else f"{len(chosen)} distinct states sampled with seed {seed}")
    click.echo(f"lead1 bnet: {network}: {net.size} variables; wrote {out}: the synchronous "
               f"step from {how}", err=True)
