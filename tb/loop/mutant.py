"""One-LSB mutants of the generated three-joint Verilog, to show the closed-loop check fails.

A mutant is a small edit of the generated text (the generator and ``rtl_out/`` are untouched);
:func:`tb.loop.runner.run_loop` builds it in its own directory.

``vmax_minus_one_lsb``
    channel 0's entry of the core's vmax table (joint 0's upper torque limit) is
    ``vmax_q - 1``. Joint 1 of the arm starts at that
    limit (a 90° step), so the torque differs by one LSB from the first sample on.
"""

from __future__ import annotations

import dataclasses
import re

__all__ = ["MUTANTS", "MutationSiteNotFound", "mutate"]

#: Names of the mutants.
MUTANTS = ("vmax_minus_one_lsb",)


class MutationSiteNotFound(RuntimeError):
    """The generated Verilog does not hold the text a mutant edits."""


def _module(text: str, name: str) -> tuple:
    m = re.search(rf"^module {re.escape(name)} ?\(.*?^endmodule", text, re.S | re.M)
    if m is None:
        raise MutationSiteNotFound(f"no module {name}")
    return m.start(), m.end()


def mutate(design, *, mutant: str):
    """``design`` (:class:`tb.launch.Design` of a ``fuzzypi3`` top) with ``mutant`` applied.

    Parameters
    ----------
    design : tb.launch.Design
    mutant : str
        One of :data:`MUTANTS`.

    Returns
    -------
    tb.launch.Design
        Same name and meta data, edited Verilog.
    """
    if mutant not in MUTANTS:
        raise ValueError(f"mutant must be one of {', '.join(MUTANTS)}, not {mutant!r}")
    if design.meta.get("design") != "fuzzypi3":
        raise ValueError(f"the mutants edit a fuzzypi3 top, not {design.meta.get('design')!r}")
    return dataclasses.replace(design, verilog=_mutate_table(design.verilog, design))


def _mutate_table(text: str, design) -> str:
    """The time-multiplexed top: channel 0's entry of the vmax table becomes vmax_q - 1, so
    joint 0's torque clamps one LSB low. The table is a tree of multiplexers on the channel
    tag's bits (hdl_gen.channels); channel 0's leaf is the else-branch of the multiplexer on
    bit 0 that chooses between channels 1 and 0: ``tag[0] ? <vmax_q[1]> : <vmax_q[0]>``."""
    vmax = [int(v) for v in design.meta["channel_limits"]["vmax_q"]]
    a, b = _module(text, design.name)
    body = text[a:b]
    sites = list(re.finditer(rf"\[0\] \? \d+'h0*{vmax[1]:x} : (\d+)'h(0*{vmax[0]:x});", body))
    if len(sites) != 1:
        raise MutationSiteNotFound(f"{design.name} holds {len(sites)} multiplexers of channels 1 "
                                   f"and 0 of the vmax table {vmax}, not one")
    m = sites[0]
    width, digits = int(m.group(1)), len(m.group(2))
    body = body[:m.start(1)] + f"{width}'h{vmax[0] - 1:0{digits}x};" + body[m.end():]
    return text[:a] + body + text[b:]
