"""The active-rule TS-FIM of a general system: only the 2^k cells that can fire.

:class:`ActiveGeneralTSFIM` is :class:`hdl_gen.general.GeneralTSFIM` for a system that
satisfies the active-rule precondition (:mod:`golden.general.active`: the full grid of ``and``
rules over the inputs that have antecedents, at most two adjacent MFs non-zero at every raw
input). Every other rule has O_r = 0 exactly, so NUM and DEN, hence every output, are the
dense machine's, bit for bit: its golden is :func:`golden.general.model.evaluate`.
"""

from __future__ import annotations

import itertools
from types import SimpleNamespace

from amaranth.hdl import Cat, Const, Module, Mux, Signal, signed, unsigned
from amaranth.lib import wiring

from golden.formats import bits_for_range
from golden.general.active import active_grid

from .active import _select
from .constmul import as_signed, const_mul
from .general import (GeneralTSFIM, _check_divider, _defuzz_tail, _linear_parts, _mf_degrees,
                      _o_max, _out_ranges, _reduce, _rhu_int, _tag, _z_bounds,
                      general_cuts, general_presets, general_signature, hardware_view)
from .ofm import AdderTree
from .pipeline import check_stages, register_cut
from .variants import ARCHS, StagedPipeline

__all__ = ["ActiveGeneralTSFIM", "active_general_segments"]


class ActiveGeneralTSFIM(StagedPipeline, wiring.Component):
    """Active-rule TS-FIM of a general system (docs/general.md "Active rules"; paper §4.2 with
    the active-rule selection of the 2-input :class:`hdl_gen.active.ActiveTSFIMM`).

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
    arch, stages, divider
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

    def __init__(self, *, plan, arch="oneshot", stages=None, divider="fixed"):
        self._plan = plan
        self._view = view = hardware_view(plan)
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
            lo, hi = (_rhu_int(v, out.z_shift) for v in _z_bounds(self._view, c))
            zl = lo if zl is None else min(zl, lo)
            zh = hi if zh is None else max(zh, hi)
            consts.add(lo if not any(c.aq) else None)
        const = consts.pop() if len(consts) == 1 and None not in consts else None
        return zl, zh, const

    def _z_consts(self, o: int, cell: int):
        """The constant Z of the cell's rule per ROM address when no candidate rule's Z on
        output o depends on an input, else None."""
        out = self._view.outputs[o]
        cons = {c.rule: c for c in out.consequents}
        if any(any(cons[r].aq) for r in self._candidates(cell)):
            return None
        return [_rhu_int(cons[r].cq << self._view.n, out.z_shift)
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
        view, grid = self._view, self._grid
        from .general_timing import build_active_fine, fine_mode
        if fine_mode(view, self._stages, self._divider):
            # a fine cut enabled (a machine placed for a clock): hdl_gen.general_timing
            build_active_fine(m, self)
            return m
        n, M, So = view.n, view.m, view.so
        cut = lambda name, data: register_cut(m, name, name in self._stages, data)

        data = cut("in", {"valid": self.in_valid,
                          **{f"x{i}": x for i, x in enumerate(self.inputs)}})
        xs = [data[f"x{i}"] for i in range(view.k)]

        # every MF degree of the grid inputs, as the dense machine computes them
        used = [(i, j) for i, f in zip(grid.inputs, grid.counts) for j in range(f)]
        mus = _mf_degrees(m, view, xs, used)

        # segment finders: j_g, the pair (j_g, j_g + 1) that holds every non-zero degree
        segs = {}
        for g, (i, pairs) in enumerate(zip(grid.inputs, grid.pairs)):
            if not self._seg_bits[g]:
                continue
            seg = Signal(range(pairs.count - 1), name=f"seg{g}")
            value = Const(pairs.values[0], seg.shape())
            for b, v in zip(pairs.bounds, pairs.values[1:]):
                # from the lowest bound up: x >= b puts x at pair v or beyond
                value = Mux(xs[i] >= Const(b, signed(n + 1)), v, value)
            m.d.comb += seg.eq(value)
            segs[g] = seg

        # the two selected degrees of each grid input
        degs = {}
        for g, (i, f) in enumerate(zip(grid.inputs, grid.counts)):
            for c in range(min(f, 2)):
                d = Signal(unsigned(M + 1), name=f"d{g}_{c}")
                if g in segs:
                    # μ_{g, j + c}, j the segment index
                    m.d.comb += d.eq(_select(segs[g], [mus[i, j + c] for j in range(f - 1)]))
                else:
                    m.d.comb += d.eq(mus[i, c])
                degs[g, c] = d

        # consequents per cell and output: the rule's linear part and constant, selected
        linear = _linear_parts(m, view, xs)
        addr = Cat(*(segs[g] for g in sorted(segs))) if segs else None
        # a ROM indexed by the segment indices; ``addr`` is rebound to the registered segment
        # indices after each cut, and ``pick`` reads it when called
        pick = (lambda entries: _select(addr, entries)) if segs else (lambda e: e[0])
        zs = {}
        for o, out in enumerate(view.outputs):
            cons = {c.rule: c for c in out.consequents}
            half = 1 << (out.z_shift - 1) if out.z_shift else 0
            for cell in range(len(self._cells)):
                rules = self._cell_rules[cell]
                zl, zh, const = self._z_range(o, cell)
                if const is not None:
                    zs[o, cell] = const                     # one constant
                    continue
                if self._z_consts(o, cell) is not None:
                    zs[o, cell] = None                      # constants by rule: O·Z in WM
                    continue
                z = Signal(signed(bits_for_range(zl, zh, signed=True)), name=f"z{o}_c{cell}")
                lins = [linear[tuple(cons[r].aq)] for r in rules]
                lins = [Const(0, 1) if v is None else v for v in lins]
                consts = [(cons[r].cq << n) + half for r in rules]
                full = pick(lins) + pick(consts)
                # Z = rhu(Σ Aq·x + Cq·2^N, z_shift), the rounding half in the constant
                m.d.comb += z.eq(full >> out.z_shift if out.z_shift else full)
                zs[o, cell] = z
        zsig = {f"z{o}_c{c}": v for (o, c), v in zs.items() if isinstance(v, Signal)}
        data = cut("mfm", {"valid": data["valid"], **{f"seg{g}": s for g, s in segs.items()},
                           **{f"d{g}_{c}": v for (g, c), v in degs.items()}, **zsig})
        zsig = {key: data[key] for key in zsig}
        segs = {g: data[f"seg{g}"] for g in segs}
        addr = Cat(*(segs[g] for g in sorted(segs))) if segs else None

        # OM: the cells' strengths, exact, times the selected weight
        ovals = []
        nodes = {}                      # min nodes shared between cells (general._reduce)
        for cell, bits in enumerate(self._cells):
            vals = [data[f"d{g}_{c}"] for g, c in enumerate(bits)]
            if self._op == "prod":
                s = vals[0]
                for j, v in enumerate(vals[1:], start=2):
                    nxt = Signal(unsigned(j * M + 1), name=f"s_c{cell}_p{j - 1}")
                    # s = t_1···t_j, exact (j·M fractional bits)
                    m.d.comb += nxt.eq(s * v)
                    s = nxt
            else:
                s = _reduce(m, [((g, c), v) for (g, c), v in zip(enumerate(bits), vals)],
                            "min", nodes)
            rules = self._cell_rules[cell]
            weighted = {}
            for w, shift in sorted({(view.rules[r].weight or 1, view.rules[r].shift)
                                    for r in rules}):
                if w == 1 and shift == 0:
                    weighted[w, shift] = s
                    continue
                sw = Signal(unsigned(So + 1), name=f"o_c{cell}_w{w}_{shift}")
                # (s·W) << shift, W a constant (shift-add)
                prod = s if w == 1 else const_mul(as_signed(s), w)
                m.d.comb += sw.eq(prod << shift if shift else prod)
                weighted[w, shift] = sw
            osig = Signal(unsigned(So + 1), name=f"o_c{cell}")
            # O = (s·W) << shift of the cell's rule: the weighted strengths selected
            m.d.comb += osig.eq(pick([weighted[view.rules[r].weight or 1, view.rules[r].shift]
                                      for r in rules]))
            ovals.append(osig)
        data = cut("om", {"valid": data["valid"], **{f"seg{g}": v for g, v in segs.items()},
                          **{f"o_c{c}": v for c, v in enumerate(ovals)}, **zsig})
        ovals = [data[f"o_c{c}"] for c in range(len(ovals))]
        zvals = {key: (data[f"z{key[0]}_c{key[1]}"] if isinstance(v, Signal) else v)
                 for key, v in zs.items()}
        segs = {g: data[f"seg{g}"] for g in segs}
        addr = Cat(*(segs[g] for g in sorted(segs))) if segs else None

        # WM: O_c·Z_oc and DEN = Σ O_c (every rule drives every output: one DEN)
        prods = {}
        bounds = {}
        for o in range(len(view.outputs)):
            for cell in range(len(self._cells)):
                zl, zh, _ = self._z_range(o, cell)
                om = self._o_max(cell)
                wl, wh = min(0, om * zl), max(0, om * zh)
                bounds[o, cell] = (wl, wh)
                a = Signal(signed(bits_for_range(wl, wh, signed=True)), name=f"a{o}_c{cell}")
                zv = zvals[o, cell]
                if zv is None:
                    # the rules' Z are constants: O·Z by shift-add for each, selected
                    table = self._z_consts(o, cell)
                    each = {}
                    for z in sorted(set(table)):
                        sig = Signal(signed(bits_for_range(min(0, om * z), max(0, om * z),
                                                           signed=True)),
                                     name=f"a{o}_c{cell}_{_tag(z)}")
                        m.d.comb += sig.eq(const_mul(as_signed(ovals[cell]), z))
                        each[z] = sig
                    m.d.comb += a.eq(pick([each[z] for z in table]))
                elif isinstance(zv, int):
                    # O·Z for a constant Z: shift-add
                    m.d.comb += a.eq(const_mul(as_signed(ovals[cell]), zv))
                else:
                    # O·Z: a multiplier
                    m.d.comb += a.eq(ovals[cell] * zv)
                prods[o, cell] = a
        _, _, (_, den_hi) = _out_ranges(view, 0)
        if view.defuzz == "wtsum":
            den = Signal(name="fired0")
            # wtsum needs only DEN = 0: no rule fired
            m.d.comb += den.eq(Cat(*ovals).any())
        else:
            den = Signal(unsigned(bits_for_range(0, max(1, den_hi), signed=False)), name="den0")
            tree = m.submodules.dm0 = AdderTree(
                bounds=[(0, self._o_max(c)) for c in range(len(self._cells))])
            for term, v in zip(tree.terms, ovals):
                m.d.comb += term.eq(v)
            # the dense DEN, exactly (every other rule adds 0)
            m.d.comb += den.eq(tree.total)
        data = cut("wm", {"valid": data["valid"], **{f"a{o}_c{c}": v
                                                     for (o, c), v in prods.items()},
                          "den0": den})

        # NUM_o = Σ_c O_c·Z_oc: the dense NUM
        sums = {"valid": data["valid"], "den0": data["den0"]}
        for o in range(len(view.outputs)):
            _, (nlo, nhi), _ = _out_ranges(view, o)
            num = Signal(signed(bits_for_range(nlo, nhi, signed=True)), name=f"num{o}")
            tree = m.submodules[f"nm{o}"] = AdderTree(
                bounds=[bounds[o, c] for c in range(len(self._cells))])
            for term, c in zip(tree.terms, range(len(self._cells))):
                m.d.comb += term.eq(data[f"a{o}_c{c}"])
            m.d.comb += num.eq(tree.total)
            sums[f"num{o}"] = num
        data = cut("sum", sums)

        _defuzz_tail(m, self, data, ["den0"] * len(view.outputs))
        return m


def active_general_segments(plan, target, divider="fixed"):
    """The active-rule machine's statement for :func:`hdl_gen.timing.place` on ``target``
    (:func:`hdl_gen.general_timing.general_segments` of its description); a one-line
    ValueError where the precondition fails."""
    from .general_timing import active_machine, general_segments

    top = ActiveGeneralTSFIM(plan=plan, divider=divider)
    top._MustUse__silence = True            # read for its description, not elaborated
    return general_segments(plan, target, machine=active_machine(top), divider=divider)
