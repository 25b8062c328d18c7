"""The active-rule TS-FIM of a general system: only the 2^k cells that can fire.

:class:`ActiveGeneralTSFIM` is :class:`hdl_gen.general.GeneralTSFIM` for a system that
satisfies the active-rule precondition (:mod:`golden.general.active`: the full grid of ``and``
rules over the inputs that have antecedents, at most two adjacent MFs non-zero at every raw
input). Every other rule has O_r = 0 exactly, so NUM and DEN, hence every output, are the
dense machine's, bit for bit: its golden is :func:`golden.general.model.evaluate`.
"""

from __future__ import annotations

import dataclasses

import itertools
from types import SimpleNamespace

from amaranth.hdl import Module
from amaranth.lib import wiring

from golden.formats import bits_for_range
from golden.general.active import active_grid
from golden.quantise import rhu

from .general import GeneralTSFIM, general_signature
from .general_view import _check_divider, _o_max, general_presets, hardware_view
from .pipeline import check_stages
from .variants import ARCHS, StagedPipeline

__all__ = ["ActiveGeneralTSFIM", "active_general_segments"]


class ActiveGeneralTSFIM(StagedPipeline, wiring.Component):
    """Active-rule TS-FIM of a general system (docs/numerics.md §5, docs/general.md §3.1; paper
    §4.2 with an active-rule selection: per input the two MFs that can be non-zero).

    For the grid inputs g (those some rule reads, F_g MFs each) and cells
    c ∈ {0, 1}^k (c_g = 0 where F_g = 1)::

        j_g   = pair(x_g)                 segment finder: MFs j_g, j_g + 1 hold every non-zero
                                          degree at x_g (constant comparisons, a mux chain)
        d_g,c = μ_{g, j_g + c}            all μ as GeneralTSFIM computes them, two selected by mux
        r(c)  = the rule of MFs (j_g + c_g)_g
        O_c   = (min_g d_g,c_g | Π_g d_g,c_g)·W_{r(c)} << shift_{r(c)}   exact at So bits
        Z_oc  = rhu(L_{r(c)} + Cq_{r(c)}·2^N + half, z_shift)  L the rule's shift-add Σ Aq·x,
                                          selected by the segment indices (a ROM of constants)
        NUM_o = Σ_c O_c·Z_oc,  DEN = Σ_c O_c                  2^k-term adder trees
        then the tail of GeneralTSFIM (fixed divider or wtsum, MID, saturation)

    Since every rule outside the cells has a zero degree, NUM_o and DEN are the dense sums.

    Parameters
    ----------
    plan : golden.general.plan.GeneralPlan
        A plan that satisfies :func:`golden.general.active.active_violation` (else a one-line
        ValueError stating why).
    arch, stages, divider, target, reset
        As :class:`GeneralTSFIM` (same cuts, same presets, same latency, same quotient).

    Attributes
    ----------
    Ports as :class:`GeneralTSFIM`: ``in_valid``, ``x0 .. x{k-1}``, ``out_valid``, ``vd`` or
    ``vd_<name>``.

    Notes
    -----
    Latency ``len(stages)``; initiation interval 1. Cost (:attr:`multipliers`): per cell k − 1
    for the product t-norm (none for min), and per cell and output 1 for O·Z unless no
    candidate rule's Z depends on an input: at most 2^k·(k − 1 + outputs), against the dense
    machine's (k − 1) per prod rule plus one per (rule, output) with a variable Z
    (:attr:`dense_multipliers`; for the paper's controller 4 against 49). No multiplier for
    the weights or the consequents: per cell the shift-add products s·W of its candidate
    rules' distinct weights, the dense machine's shift-add linear parts Σ Aq·x and, for
    constant consequents, the shift-add O·Z of each distinct constant are selected by the
    segment indices (multiplexer trees). Every MF degree is still computed (shift-add ramps)
    and two per input selected; per grid input one segment finder of ``len(bounds)``
    comparators.
    """

    def __init__(self, *, plan, arch="oneshot", stages=None, divider="fixed", target=None,
                 reset="all", select="bank", bank_delay=0, bank_extra=(), bank_tail=0):
        from .general_timing import laid_out
        from .pipeline import check_reset

        self._plan = plan
        self._reset = check_reset(reset)
        # target: the device the machine is laid out for (ECP5: its multiplier operands in
        # the 17-bit tiles of hdl_gen.general_timing.tile_bits; the registered multipliers of
        # hdl_gen.dsp); None: no layout choice
        self._view = view = laid_out(hardware_view(plan), target)
        self._grid = grid = active_grid(plan)
        if arch not in ARCHS:
            raise ValueError(f"arch must be one of {', '.join(map(repr, ARCHS))}, "
                             f"not {arch!r}")
        self._divider = _check_divider(view, divider)
        self._presets = general_presets(view, divider)
        # the ROM address: the segment index j_g of every grid input with F_g >= 3
        self._seg_bits = tuple(max(f - 2, 0).bit_length() for f in grid.counts)
        self._cells = tuple(itertools.product(*(range(min(f, 2)) for f in grid.counts)))
        size = 1 << sum(self._seg_bits)
        self._cell_rules = tuple(tuple(self._rule_at(addr, c) for addr in range(size))
                                 for c in self._cells)
        ops = {view.rules[r].op for r in range(len(view.rules))}
        if len(ops) != 1 or len({view.rules[r].s_frac for r in range(len(view.rules))}) != 1:
            raise ValueError("the active machine needs one operator and one strength format "
                             "for every rule")
        self._op = ops.pop()
        # every cut point: the coarse ones and those of the machine placed for a clock
        from .general_timing import active_machine, fine_cuts
        self._cuts = fine_cuts(view, active_machine(self), divider=self._divider)
        self._stages = (self._presets[arch] if stages is None
                        else check_stages(stages, self._cuts))
        members, self._out_ports = general_signature(view)
        # a retunable core (docs/tunable.md): its weights and consequents in a register bank
        # on AXI4-Lite
        from .tunable import attach_bank

        self._bank, self._params = attach_bank(plan, members, len(self._stages), select,
                                               bank_delay, bank_extra, bank_tail)
        super().__init__(members)
        #: the input and output ports, in order
        self.inputs = [getattr(self, f"x{i}") for i in range(view.k)]
        self.outputs = [getattr(self, p) for p in self._out_ports]

    def _rule_at(self, addr: int, cell: tuple) -> int:
        """Rule of ``cell`` at ROM address ``addr`` (an address past some F_g − 2 reads as
        j_g = 0: it never occurs)."""
        js, off = [], 0
        for f, bits in zip(self._grid.counts, self._seg_bits):
            j = (addr >> off) & ((1 << bits) - 1)
            js.append(j if j <= max(f - 2, 0) else 0)
            off += bits
        return self._grid.rule([j + c for j, c in zip(js, cell)])

    # -- properties --------------------------------------------------------------------------

    @property
    def plan(self):
        return self._plan

    @property
    def view(self):
        return self._view

    @property
    def params(self):
        """A retunable core's parameters (:class:`hdl_gen.tunable.Params`), else None."""
        return getattr(self, "_params", None)

    @property
    def regbank(self):
        """A retunable core's :class:`hdl_gen.regbank.RegisterBank`, else None."""
        return getattr(self, "_bank", None)

    @property
    def divider(self) -> str:
        """The quotient of the ``wtaver`` outputs (as :attr:`GeneralTSFIM.divider`)."""
        return self._divider

    @property
    def grid(self):
        """The :class:`golden.general.active.ActiveGrid` of the plan."""
        return self._grid

    @property
    def rules(self) -> str:
        return "active"

    @property
    def cells(self) -> int:
        """Active cells: 2^k for k grid inputs of two MFs or more."""
        return len(self._cells)

    @property
    def output_ports(self) -> tuple:
        return self._out_ports

    def _candidates(self, cell: int) -> list:
        return sorted(set(self._cell_rules[cell]))

    def _z_range(self, o: int, cell: int):
        """(zl, zh, constant or None): the hull of the candidate rules' Z on output o; the
        third item is the one constant Z of every candidate when none depends on an input
        and all are equal."""
        out = self._view.outputs[o]
        cons = {c.rule: c for c in out.consequents}
        zl = zh = None
        consts = set()
        for r in self._candidates(cell):
            c = cons[r]
            lo, hi = c.z_min, c.z_max
            zl = lo if zl is None else min(zl, lo)
            zh = hi if zh is None else max(zh, hi)
            consts.add(lo if not any(c.aq) and self._view.tunable is None else None)
        const = consts.pop() if len(consts) == 1 and None not in consts else None
        return zl, zh, const

    def _z_consts(self, o: int, cell: int):
        """The constant Z of the cell's rule per ROM address when no candidate rule's Z on
        output o depends on an input, else None."""
        out = self._view.outputs[o]
        cons = {c.rule: c for c in out.consequents}
        if self._view.tunable is not None or any(any(cons[r].aq)
                                                  for r in self._candidates(cell)):
            return None
        return [rhu(cons[r].cq << self._view.n, out.z_shift)
                for r in self._cell_rules[cell]]

    def _o_max(self, cell: int) -> int:
        return max(_o_max(self._view, r) for r in self._candidates(cell))

    @property
    def multipliers(self) -> int:
        """Hardware multipliers (see the class notes)."""
        return len(self.multiplier_widths)

    @property
    def multiplier_widths(self) -> tuple:
        """(width a, width b) of every hardware multiplier: the prod chains and the O·Z
        products whose Z depends on an input."""
        view = self._view
        m, p = view.m, len(self._grid.inputs)
        out = []
        for cell in range(len(self._cells)):
            if self._op == "prod":
                out += [((j - 1) * m + 1, m + 1) for j in range(2, p + 1)]
        if view.tunable is not None:
            # per cell s·W (the selected weight field); per cell and output Aq_i·x_i and O·Z
            fm = view.tunable
            s_frac = view.rules[0].s_frac
            out += [(s_frac + 1, fm.weight_width)] * len(self._cells)
            for o in range(len(view.outputs)):
                for cell in range(len(self._cells)):
                    zl, zh, _ = self._z_range(o, cell)
                    out += [(fm.coef_width, view.n + 1)] * view.k
                    out.append((bits_for_range(0, self._o_max(cell), signed=False),
                                bits_for_range(zl, zh, signed=True)))
            if fm.m is not None:
                # --tunable all: delta·k per ramp side of every MF of the grid inputs
                out += [(sp.delta.width, fm.k_width)
                        for i, f in zip(self._grid.inputs, self._grid.counts)
                        for j in range(f) for sp in view.mfs[i][j].ramps
                        if sp.lo != sp.hi]
            return tuple(out)
        for o in range(len(view.outputs)):
            for cell in range(len(self._cells)):
                zl, zh, _ = self._z_range(o, cell)
                if self._z_consts(o, cell) is None:
                    out.append((bits_for_range(0, self._o_max(cell), signed=False),
                                bits_for_range(zl, zh, signed=True)))
        return tuple(out)

    @property
    def dense_multipliers(self) -> int:
        """Multipliers of the dense machine of the same plan (:class:`GeneralTSFIM`)."""
        # GeneralTSFIM's own count, read off the same view (no component built)
        return GeneralTSFIM.multipliers.fget(SimpleNamespace(_view=self._view))

    # -- hardware ----------------------------------------------------------------------------

    def elaborate(self, platform):
        m = Module()
        from .general_timing import build_active_fine

        if self.regbank is not None:
            from .tunable import connect_bank

            connect_bank(m, self, self.regbank)
        build_active_fine(m, self)
        return m


def active_general_segments(plan, target, divider="fixed"):
    """The active-rule machine's statement for :func:`hdl_gen.timing.place` on ``target``
    (:func:`hdl_gen.general_timing.general_segments` of its description); a one-line
    ValueError where the precondition fails."""
    from .general_timing import active_machine, general_segments

    top = ActiveGeneralTSFIM(plan=plan, divider=divider, target=target)
    top._MustUse__silence = True            # read for its description, not elaborated
    if top.regbank is not None:
        top.regbank._MustUse__silence = True
    return general_segments(plan, target, machine=active_machine(top), divider=divider)
