"""Constant tables read by an index: a tree of 2:1 multiplexers on the index bits.

The active-rule machine (:mod:`hdl_gen.general_active`, :mod:`hdl_gen.general_timing`) selects its
candidate rules' degrees, consequents and constants with :func:`select`.
"""

from __future__ import annotations

from amaranth.hdl import Mux, Value

__all__ = ["select", "select_low"]


def select_low(index, entries, bits):
    """The first stage of :func:`select` split at index bit ``bits``: per value of the high
    bits of ``index``, the entry the low ``bits`` bits select (a list of
    ``2^(len(index) − bits)`` values). ``select(index, select_low(index, entries, bits),
    low=bits)`` is ``select(index, entries)``, node for node."""
    index = Value.cast(index)
    width = len(index)
    entries = list(entries) + [entries[-1]] * ((1 << width) - len(entries))
    size = 1 << bits
    return [select(index[:bits], entries[lo:lo + size]) if bits else entries[lo]
            for lo in range(0, 1 << width, size)]


def select(index, entries, *, low=0):
    """``entries[index]`` as a tree of 2:1 multiplexers on the bits of ``index`` (entries past
    the end read as the last one); equal halves collapse, so constant tables stay small. With
    ``low``, the entries are indexed by the bits of ``index`` from ``low`` up (the low bits
    already applied, :func:`select_low`)."""
    index = Value.cast(index)
    width = len(index)
    if low:
        full = list(entries) + [entries[-1]] * ((1 << (width - low)) - len(entries))
        entries = [full[i >> low] for i in range(1 << width)]
    else:
        entries = list(entries) + [entries[-1]] * ((1 << width) - len(entries))

    def same(a, b):
        return a is b or (isinstance(a, int) and isinstance(b, int) and a == b)

    def tree(lo, bit):
        if bit < low:
            return entries[lo]
        half = 1 << bit
        if all(same(entries[lo + i], entries[lo]) for i in range(2 * half)):
            return entries[lo]
        return Mux(index[bit], tree(lo + half, bit - 1), tree(lo, bit - 1))

    return tree(0, width - 1)
