"""Constant tables read by an index: a tree of 2:1 multiplexers on the index bits.

The active-rule machine (:mod:`hdl_gen.general_active`, :mod:`hdl_gen.general_timing`) selects its
candidate rules' degrees, consequents and constants with :func:`select`.
"""

from __future__ import annotations

from amaranth.hdl import Mux, Value

__all__ = ["select"]


def select(index, entries):
    """``entries[index]`` as a tree of 2:1 multiplexers on the bits of ``index`` (entries past
    the end read as the last one); equal halves collapse, so constant tables stay small."""
    index = Value.cast(index)
    width = len(index)
    entries = list(entries) + [entries[-1]] * ((1 << width) - len(entries))

    def same(a, b):
        return a is b or (isinstance(a, int) and isinstance(b, int) and a == b)

    def tree(lo, bit):
        if bit < 0:
            return entries[lo]
        half = 1 << bit
        if all(same(entries[lo + i], entries[lo]) for i in range(2 * half)):
            return entries[lo]
        return Mux(index[bit], tree(lo + half, bit - 1), tree(lo, bit - 1))

    return tree(0, width - 1)
