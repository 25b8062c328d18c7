"""The one structure of the general TS-FIM: its cut points, its segments, its hardware.

The structure of the general machine (:class:`hdl_gen.general.GeneralTSFIM`,
:class:`hdl_gen.general_active.ActiveGeneralTSFIM`): every block is a sequence of short steps
with a cut point after each (``docs/general.md`` §3.2, "Placed for a clock"). The cuts of
:func:`hdl_gen.general.general_cuts` are among them (``mfm`` and ``om`` after the last step of
their blocks, ``wm`` the products, ``sum`` the roots of the trees), so the presets are these
cuts of this structure; ``--fmax MHZ --target xc6v|ecp5`` places cuts with
:func:`hdl_gen.timing.place` from the machine's own statement, :func:`general_segments` (the
coarse cuts alone close segments far longer than a 100 MHz period at N = 12: a 48-bit exact
product strength times a weight, a six-rule adder tree of 70-bit terms):

==============  ==========================================================================
cut             what is registered
==============  ==========================================================================
in              the inputs
mfm_1 .. mfm    after step j of the MFM lanes, run side by side (one lane per MF some rule
                reads and one per distinct linear consequent part): ramps δ, the levels of
                the shift-add tree of δ·k, rhu, sat, min(rise, fall); vertical edges one
                comparison; tables the ROM read (S_i, D_i, r), the word once more (a block
                RAM's read is slow), the levels of the shift-add tree of D_i·r, rhu,
                S_i + step; consequents the levels of the shift-add tree of Σ Aq·x, then
                Z = (Σ + Cq·2^N + half) >> z_shift; the active machine's segment finders
om_1 .. om      after step j of the OM lanes (one per rule; the active machine: one per cell,
                its two degrees per input selected first, and one per cell and output for
                Z, selected by the segments): the negations 2^M − μ, the levels
                of a balanced min/max tree, or per product of a ``prod`` chain a register in
                front of its multipliers (kept, the net to their sites), the 17-bit tiles'
                products and the levels of their sum; the levels of the shift-add tree of
                s·W; O_r
wm_in           O_r and Z_or once more, kept, in front of the O·Z multipliers (placed for
                a target with registered multipliers, hdl_gen.dsp: their input registers,
                and O_r and the Z_or of the shift-add terms in the fabric)
wm_p            placed for such a target: the multipliers' pipeline registers (and the
                fabric values beside them)
wm              the tiles' products O_r[17-bit tile]·Z_or[tile] (and the shift-add terms of
                O·Z where O or Z is a constant); placed for such a target, the products
                come out of the multipliers' output registers
t1 .. t<D−1>    level k of every adder tree (each NUM_o sums the terms of its products, each
                DEN the O_r of its rules; ``wtsum``: DEN is the "some rule fired" OR)
sum             the roots NUM_o and DEN
fp2f .. div     wtaver: the fixed dividers (:class:`hdl_gen.quotient.QuotientPath`)
round           wtsum: rhu(NUM_o, So + zf − N) − D_o, one adder
out             the outputs
==============  ==========================================================================

The products and sums are exact and the roundings those of the golden model,
:func:`golden.general.model.evaluate`. :func:`fine_mode` tells whether a stage list enables a
cut beyond the coarse list.
"""

from __future__ import annotations

import dataclasses
import re

from amaranth.hdl import Cat, Const, Module, Mux, Signal, signed, unsigned
from amaranth.lib import wiring
from amaranth.lib.memory import Memory
from amaranth.lib.wiring import In, Out

from golden.formats import bits_for_range

from .carry import fused
from .constmul import as_signed, csd_digits
from .general_view import (_driven, _o_max, _out_ranges, _quotient_plan, _quotient_size,
                           _steps, general_cuts, hardware_view)
from .mux import select, select_low
from .pipeline import register_cut
from .quotient import QuotientPath

__all__ = ["TILE", "tile_bits", "laid_out", "wm_cuts", "fine_cuts", "fine_mode", "general_segments", "build_fine", "finish_fine",
           "build_active_fine", "active_machine"]

#: Width of the unsigned operand tiles of a hard product (an 18 x 18 signed multiplier such as
#: the ECP5 MULT18X18D takes two of them, or one and a signed top tile of up to 18 bits).
TILE = 17


# -- costs ----------------------------------------------------------------------------------

def _ns(cost, d) -> float:
    """Delay of a step's ``cost`` on the delay model ``d``: the sum of its items ``("add", w)``,
    ``("cmp", w)`` (a comparison whose result selects a word), ``("lut", levels)``,
    ``("mul",)``, ``("route",)``, ``("fan",)`` (a register's net to its copies, one per
    reader), ``("ram",)`` and ``("max", cost, cost, ...)`` (logic side by side)."""
    total = 0.0
    for item in cost:
        kind = item[0]
        if kind == "add":
            total += d.add(item[1])
        elif kind == "cmp":
            total += d.cmp(item[1])
        elif kind == "lut":
            total += d.lut(item[1])
        elif kind == "mul":
            total += d.mul_ns
        elif kind == "route":
            total += d.mul_route_ns
        elif kind == "fan":
            total += d.fan_ns
        elif kind == "ram":
            total += d.ram_out_ns
        elif kind == "max":
            total += max(_ns(c, d) for c in item[1:])
        else:                                                  # pragma: no cover
            raise ValueError(f"unknown cost {item!r}")
    return total


# -- signed adder trees ---------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class _Term:
    """A tree term: the stored value lies in [lo, hi]; it counts ``sign``·value. ``tz``: its
    low bits that are always 0 (a shifted copy); ``chain``: the carry-chain bits of the adder
    that formed it (0: none, a leaf or a term passed through a level)."""

    lo: int
    hi: int
    sign: int = 1
    tz: int = 0
    chain: int = 0

    @property
    def width(self) -> int:
        return bits_for_range(self.lo, self.hi, signed=True)


def _combine(a: _Term, b: _Term) -> _Term:
    # synthesis keeps the low bits where one addend is 0 out of the carry chain (a sum starts
    # at the higher of the two zero runs; a difference, conservatively, at the lower)
    if a.sign == b.sign:
        out, start = _Term(a.lo + b.lo, a.hi + b.hi, a.sign), max(a.tz, b.tz)
    else:
        p, q = (a, b) if a.sign > 0 else (b, a)
        out, start = _Term(p.lo - q.hi, p.hi - q.lo, 1), min(a.tz, b.tz)
    return dataclasses.replace(out, tz=min(a.tz, b.tz), chain=max(1, out.width - start))


def _chain(level) -> int:
    """The longest carry chain of a tree level (:func:`_tree_levels`)."""
    return max(t.chain for t in level)


def _round_chain(root: _Term, g: int) -> int:
    """Carry-chain bits of ``rhu(±root, g)`` = ``(±root + 2^(g−1)) >> g``: none when g = 0 or
    when the half falls in the zero run of a positive root (no carry), else from bit g − 1."""
    if g == 0 or (root.sign > 0 and root.tz >= g):
        return 0
    return root.width + 1 - (min(root.tz, g - 1) if root.sign < 0 else g - 1)


def _add_cost(bits: int) -> tuple:
    """The cost of a ``bits``-bit adder (nothing for 0 bits: wiring)."""
    return (("add", bits),) if bits else ()


def _tree_levels(terms) -> list:
    """The levels of a balanced tree of ``terms`` (:class:`_Term`): a list, one entry per level,
    of the level's terms; empty for one term."""
    levels = []
    cur = list(terms)
    while len(cur) > 1:
        nxt = [_combine(cur[j], cur[j + 1]) for j in range(0, len(cur) - 1, 2)]
        if len(cur) % 2:
            nxt.append(dataclasses.replace(cur[-1], chain=0))
        levels.append(nxt)
        cur = nxt
    return levels


def _tree_level(m, values, terms, name) -> tuple:
    """One level of a signed tree: ``(values, terms)`` of the next level (pairs added or
    subtracted as their signs say)."""
    out_v, out_t = [], []
    for j in range(0, len(values) - 1, 2):
        (a, ta), (b, tb) = (values[j], terms[j]), (values[j + 1], terms[j + 1])
        t = _combine(ta, tb)
        node = Signal(signed(t.width), name=f"{name}_{j // 2}")
        if ta.sign == tb.sign:
            m.d.comb += node.eq(as_signed(a) + as_signed(b))
        elif ta.sign > 0:
            m.d.comb += node.eq(as_signed(a) - as_signed(b))
        else:
            m.d.comb += node.eq(as_signed(b) - as_signed(a))
        out_v.append(node)
        out_t.append(t)
    if len(values) % 2:
        out_v.append(values[-1])
        out_t.append(terms[-1])
    return out_v, out_t


def _shift_terms(lo, hi, k) -> list:
    """The :class:`_Term` of each CSD digit of ``value·k`` for a value in [lo, hi], with the
    digit's shift: ``[(shift, term), ...]``."""
    return [(s, _Term(lo << s, hi << s, sign, tz=s)) for s, sign in csd_digits(k)]


def _shape_range(shape) -> tuple:
    w = shape.width
    return (-(1 << (w - 1)), (1 << (w - 1)) - 1) if shape.signed else (0, (1 << w) - 1)


# -- lanes: blocks as sequences of steps ----------------------------------------------------

class _Lane:
    """One block as a sequence of steps ``(cost, build)``; ``build(m, state) -> state``
    (dicts of values) adds the step's logic. A cut after every step registers the state."""

    def __init__(self, name):
        self.name = name
        self.steps = []

    def step(self, cost, build):
        self.steps.append((tuple(cost), build))
        return self


def _step_names(prefix, lanes) -> tuple:
    count = max((len(lane.steps) for lane in lanes), default=0)
    return tuple(f"{prefix}_{j}" for j in range(1, count)) + (prefix,)


def _step_costs(lanes, d) -> list:
    count = max((len(lane.steps) for lane in lanes), default=0)
    return [max((_ns(lane.steps[j][0], d) for lane in lanes if j < len(lane.steps)),
                default=0.0) for j in range(max(count, 1))]


# -- the machine's blocks as lanes ----------------------------------------------------------

def _sat_steps(name, w, one, rw, target=None) -> list:
    """μ = sat(rounded, 0, 2^M) of a ramp whose rounded value is ``rw`` bits: the
    comparisons, then the multiplexers (two steps). On a target of :mod:`hdl_gen.carry`
    the comparison with 2^M is the sign of a subtraction, on the carry chain."""
    def compare(m, state):
        rounded = state["v"]
        if not fused(target):
            return {"v": rounded[:w], "lt": rounded < 0, "gt": rounded > one}
        # rounded > one as the sign of rounded − (one + 1): Yosys turns a comparison with a
        # constant into a tree of LUTs and multiplexers (three levels on ECP5, whose nets
        # the placer may stretch across the die), a subtraction into one carry chain
        # (wide enough for both operands: 2^M may lie beyond rounded's own range)
        over = Signal(signed(max(rw, (one + 1).bit_length() + 1) + 1), name=f"{name}_over")
        m.d.comb += over.eq(rounded - (one + 1))
        return {"v": rounded[:w], "lt": rounded < 0, "gt": ~over[-1]}

    def sat(m, state):
        mu = Signal(unsigned(w), name=f"{name}_mu")
        m.d.comb += mu.eq(Mux(state["lt"], Const(0, w),
                              Mux(state["gt"], Const(one, w), state["v"])))
        return {"v": mu}

    return [((("add", rw),), compare), ((("lut", 2),), sat)]


def _tun_ramp_side_steps(view, r, name, params, fields):
    """Steps of one side of a piecewise MF in a ``--tunable all`` core: its breakpoints and
    its slope are fields (``fields`` = (lo, hi, k) names, :func:`hdl_gen.tunable.mf_fields`)
    read from the register bank; delta, then delta·k (a multiplier), rhu(·, G), sat."""
    n, t = view.n, view.t
    f = max(n, t)
    one = view.one
    lo_f, hi_f, k_f = fields
    if r.lo == r.hi:
        def edge(m, state):
            mu = Signal(unsigned(one.bit_length()), name=f"{name}_edge")
            xf = state["x"] << (f - n)
            at = params.get(lo_f if r.direction == "rise" else hi_f) << (f - t)
            cond = (xf >= at) if r.direction == "rise" else (xf <= at)
            m.d.comb += mu.eq(Mux(cond, one, 0))
            return {"v": mu}
        return [((("add", f + 2 + 2 * t),), edge)]

    def delta(m, state):
        sig = Signal(r.delta.shape(), name=f"{name}_delta")
        x_f = state["x"] << (f - n)
        if r.direction == "fall":
            m.d.comb += sig.eq((params.get(hi_f) << (f - t)) - x_f)
        else:
            m.d.comb += sig.eq(x_f - (params.get(lo_f) << (f - t)))
        return {"v": sig}

    def mul(m, state):
        prod = Signal(r.product.shape(), name=f"{name}_prod")
        # delta·k: the slope field (a multiplier)
        m.d.comb += prod.eq(state["v"] * params.get(k_f))
        return {"v": prod}

    half = 1 << (r.g - 1)
    plo, phi = _shape_range(r.product.shape())
    rw = bits_for_range((plo + half) >> r.g, (phi + half) >> r.g, signed=True)

    def rounding(m, state):
        rounded = Signal(signed(rw), name=f"{name}_round")
        m.d.comb += rounded.eq((state["v"] + Const(half)) >> r.g)
        return {"v": rounded}

    return [((("add", r.delta.width),), delta), ((("mul",),), mul),
            ((("add", r.product.width - r.g + 1),), rounding)] + _sat_steps(
                name, r.mu.width, one, rw, view.dsp)


def _ramp_side_steps(view, r, name):
    """Steps of one side of a piecewise MF (``r`` a RampPlan, or a vertical edge)."""
    n, t = view.n, view.t
    f = max(n, t)
    one = view.one
    steps = []
    if r.lo == r.hi:
        def edge(m, state):
            mu = Signal(unsigned(one.bit_length()), name=f"{name}_edge")
            xf = state["x"] << (f - n)
            at = Const(r.lo << (f - t))
            cond = (xf >= at) if r.direction == "rise" else (xf <= at)
            m.d.comb += mu.eq(Mux(cond, one, 0))
            return {"v": mu}
        steps.append(((("add", f + 2), ("lut", 1)), edge))
        return steps

    dlo, dhi = _shape_range(r.delta.shape())
    digits = _shift_terms(dlo, dhi, r.k)
    levels = _tree_levels([tm for _, tm in digits])
    root = levels[-1][0] if levels else digits[0][1]

    def delta(m, state):
        sig = Signal(r.delta.shape(), name=f"{name}_delta")
        x_f = state["x"] << (f - n)
        if r.direction == "fall":
            m.d.comb += sig.eq(Const(r.hi << (f - t)) - x_f)
        else:
            m.d.comb += sig.eq(x_f - Const(r.lo << (f - t)))
        return {"v": [sig << s for s, _ in digits], "v_t": [tm for _, tm in digits]}

    steps.append(((("add", r.delta.width),), delta))
    for lv, level in enumerate(levels, start=1):
        def build(m, state, lv=lv):
            values, terms = _tree_level(m, state["v"], state["v_t"], f"{name}_k{lv}")
            return {"v": values, "v_t": terms}
        steps.append(((("add", _chain(level)),), build))
    half = 1 << (r.g - 1) if r.g else 0
    if root.sign > 0:
        rlo, rhi = (root.lo + half) >> r.g, (root.hi + half) >> r.g
    else:
        rlo, rhi = (half - root.hi) >> r.g, (half - root.lo) >> r.g
    rw = bits_for_range(rlo, rhi, signed=True)

    def rounding(m, state):
        v, tm = state["v"][0], state["v_t"][0]
        rounded = Signal(signed(rw), name=f"{name}_round")
        total = (as_signed(v) + Const(half)) if tm.sign > 0 else (Const(half) - as_signed(v))
        m.d.comb += rounded.eq(total >> r.g)
        return {"v": rounded}

    steps.append((_add_cost(_round_chain(root, r.g)), rounding))
    return steps + _sat_steps(name, r.mu.width, one, rw, view.dsp)


def _mf_lane(view, i, j, params=None) -> _Lane:
    """The lane of MF j of input i: state ``{"x"}`` in, ``{"mu"}`` out (the integers of
    the golden model's μ_ij); ``params`` the register bank of a ``--tunable all`` core (its
    breakpoints and slopes are fields)."""
    mf = view.mfs[i][j]
    name = f"mf{i}_{j}"
    lane = _Lane(name)
    M = view.m
    if mf.kind == "table":
        if view.tunable is not None and view.tunable.m is not None:
            _tun_table_steps(lane, view, mf.table, name, params, i, j)
        else:
            _table_steps(lane, view, mf.table, name)
        return lane
    if view.tunable is not None and view.tunable.m is not None:
        from .tunable import mf_fields

        sides = [_tun_ramp_side_steps(view, r, f"{name}_{r.direction}", params,
                                      mf_fields(view, i, j, e))
                 for e, r in enumerate(mf.ramps)]
    else:
        sides = [_ramp_side_steps(view, r, f"{name}_{r.direction}") for r in mf.ramps]
    count = max(len(side) for side in sides)
    for k in range(count):
        cost = (("max",) + tuple(side[k][0] for side in sides if k < len(side)),)

        def build(m, state, k=k):
            out = {}
            for p, side in enumerate(sides):
                sub = {"x": state["x"]} if k == 0 else _unprefix(state, f"s{p}_")
                if k < len(side):
                    sub = side[k][1](m, sub)
                out.update({f"s{p}_{key}": v for key, v in sub.items()})
            if k == count - 1 and len(sides) == 1:
                return {"mu": out["s0_v"]}
            return out

        lane.step(cost, build)
    if len(sides) == 2:
        # tri, trap: min(rise, fall) in two steps, a cut between them: the comparison (an
        # expression: without a cut the Verilog is that of the comparison in the multiplexer),
        # then the multiplexer
        def compare(m, state):
            a, b = state["s0_v"], state["s1_v"]
            return {"s0_v": a, "s1_v": b, "lt": a < b}

        def minimum(m, state):
            a, b = state["s0_v"], state["s1_v"]
            mu = Signal(unsigned(M + 1), name=f"mu{i}_{j}")
            m.d.comb += mu.eq(Mux(state["lt"], a, b))
            return {"mu": mu}

        lane.step((("cmp", M + 2),), compare)
        lane.step((("lut", 1),), minimum)
    return lane


def _unprefix(state, prefix) -> dict:
    return {k[len(prefix):]: v for k, v in state.items() if k.startswith(prefix)}


def _table_steps(lane, view, plan, name):
    """Steps of a smooth MF by table (:class:`hdl_gen.table_mf.TableMF`'s integers)."""
    from .table_mf import table_words
    from .timing import log4

    n, b, sh = view.n, plan.b, plan.shift
    words, sw, dw = table_words(plan)

    def rom(m, state):
        x = state["x"]
        u = Signal(unsigned(n + 1), name=f"{name}_u")
        m.d.comb += u.eq(Cat(x[:n], ~x[n]))
        mem = m.submodules[f"{name}_rom"] = Memory(shape=unsigned(sw + dw), depth=len(words),
                                                   init=words)
        rd = mem.read_port(domain="comb")
        m.d.comb += rd.addr.eq(u[sh:])
        s_i = Signal(unsigned(sw), name=f"{name}_s")
        m.d.comb += s_i.eq(rd.data[:sw])
        if sh == 0:
            return {"mu": s_i}
        d_i = Signal(signed(dw), name=f"{name}_d")
        r = Signal(unsigned(sh), name=f"{name}_r")
        m.d.comb += [d_i.eq(rd.data[sw:].as_signed()), r.eq(u[:sh])]
        return {"s": s_i, "d": d_i, "r": r}

    lane.step((("lut", log4(1 << b) + 1),), rom)
    # the word once more in the fabric: with a cut after the read, synthesis may put the table
    # in a block RAM, whose output is slow
    lane.step((("ram",),), lambda m, state: dict(state))
    if sh == 0:
        return
    _interp_steps(lane, name, sh, sw, dw)


def _tun_table_steps(lane, view, plan, name, params, i, j):
    """Steps of a smooth MF of a ``--tunable all`` core: its samples S_0 .. S_(2^b) are fields
    (:func:`hdl_gen.tunable.sample_fields`) read from the register bank. S_i and S_(i+1) by
    two multiplexers indexed by i (each sample its own bank's, :class:`hdl_gen.tunable.Params`),
    then D = S_(i+1) − S_i (signed M + 2 bits: any samples), then the interpolation of
    :func:`_table_steps` (the shift-add tree of D·r, rhu, S_i + step)."""
    from .tunable import sample_fields

    n, b, sh = view.n, plan.b, plan.shift
    sw = plan.m + 1
    names = sample_fields(view, i, j)

    def pick(m, state):
        x = state["x"]
        u = Signal(unsigned(n + 1), name=f"{name}_u")
        m.d.comb += u.eq(Cat(x[:n], ~x[n]))
        fields = [params.get(f) for f in names]
        s_i = Signal(unsigned(sw), name=f"{name}_s")
        # S_i: the sample the top b bits of u select
        m.d.comb += s_i.eq(select(u[sh:], fields[:-1]))
        if sh == 0:
            return {"mu": s_i}
        s_next = Signal(unsigned(sw), name=f"{name}_s1")
        r = Signal(unsigned(sh), name=f"{name}_r")
        m.d.comb += [s_next.eq(select(u[sh:], fields[1:])), r.eq(u[:sh])]
        return {"s": s_i, "s1": s_next, "r": r}

    # b levels of 2:1 multiplexers on the fields, and the bank's choice in front of them
    lane.step((("lut", b + 1),), pick)
    if sh == 0:
        return
    dw = sw + 1

    def diff(m, state):
        d_i = Signal(signed(dw), name=f"{name}_d")
        # D_i = S_(i+1) − S_i: exact for any two samples of M + 1 bits
        m.d.comb += d_i.eq(state["s1"] - state["s"])
        return {"s": state["s"], "d": d_i, "r": state["r"]}

    lane.step((("add", dw),), diff)
    _interp_steps(lane, name, sh, sw, dw)


def _interp_steps(lane, name, sh, sw, dw):
    """The interpolation of a table MF from state ``{"s", "d", "r"}`` (S_i of ``sw`` bits,
    D_i signed ``dw`` bits, r of ``sh`` bits): the shift-add tree of D_i·r, rhu(·, sh),
    μ = S_i + step."""
    dlo, dhi = -(1 << (dw - 1)), (1 << (dw - 1)) - 1
    terms = [_Term(min(0, dlo << k), max(0, dhi << k), tz=k) for k in range(sh)]
    levels = _tree_levels(terms)

    def first(m, state):
        vals = []
        for k in range(sh):
            tm = Signal(signed(terms[k].width), name=f"{name}_pp{k}")
            # bit k of r selects D_i·2^k
            m.d.comb += tm.eq(Mux(state["r"][k], state["d"] << k, 0))
            vals.append(tm)
        values, ts = (vals, terms) if not levels else _tree_level(m, vals, terms,
                                                                   f"{name}_l1")
        return {"s": state["s"], "p": values, "p_t": ts}

    lane.step((("lut", 1),) + ((("add", _chain(levels[0])),) if levels else ()), first)
    for lv, level in enumerate(levels[1:], start=2):
        def build(m, state, lv=lv):
            values, ts = _tree_level(m, state["p"], state["p_t"], f"{name}_l{lv}")
            return {"s": state["s"], "p": values, "p_t": ts}
        lane.step((("add", _chain(level)),), build)
    root = levels[-1][0] if levels else terms[0]

    def rounding(m, state):
        step = Signal(signed(dw + 1), name=f"{name}_step")
        # rhu(D_i·r, N + 1 − b): between 0 and D_i
        m.d.comb += step.eq((as_signed(state["p"][0]) + Const(1 << (sh - 1))) >> sh)
        return {"s": state["s"], "step": step}

    lane.step(_add_cost(_round_chain(root, sh)), rounding)

    def total(m, state):
        mu = Signal(unsigned(sw), name=f"{name}_mu")
        m.d.comb += mu.eq((state["s"] + state["step"])[:sw])
        return {"mu": mu}

    lane.step((("add", sw + 1),), total)


def _consequent_lane(view, key, zs) -> _Lane:
    """The lane of one linear part ``key`` (Aq per input) and the consequents ``zs``
    (``[(o, rule, const, z_shift, zl, zh), ...]``) that add their constant to it: state
    ``{"x0".."x{k-1}"}`` in, ``{"z{o}_{r}"}`` out (``zs`` None: ``{"lin"}``, the sum
    alone)."""
    n = view.n
    name = "lin_" + "_".join((f"m{-a}" if a < 0 else str(a)) for a in key)
    lane = _Lane(name)
    xlo, xhi = -(1 << n), (1 << n) - 1
    digits = [(i, s, tm) for i, a in enumerate(key) if a for s, tm in _shift_terms(xlo, xhi, a)]
    levels = _tree_levels([tm for _, _, tm in digits])
    root = levels[-1][0] if levels else digits[0][2]

    def terms(state):
        return ([state[f"x{i}"] << s for i, s, _ in digits], [tm for _, _, tm in digits])

    for lv, level in enumerate(levels, start=1):
        def build(m, state, lv=lv):
            values, ts = terms(state) if lv == 1 else (state["v"], state["v_t"])
            values, ts = _tree_level(m, values, ts, f"{name}_l{lv}")
            return {"v": values, "v_t": ts}
        lane.step((("add", _chain(level)),), build)

    def finish(m, state, part=None):
        # the sum (or a copy of it, fans_out), or the one term itself
        values, ts = ((state["v"], state["v_t"]) if levels or "v" in state
                      else terms(state))
        v, tm = values[0], ts[0]
        if zs is None:
            # the linear part alone (the active machine selects its constant)
            lin = Signal(signed(tm.width + 1), name=name)
            m.d.comb += lin.eq(as_signed(v) if tm.sign > 0 else -as_signed(v))
            return {"lin": lin}
        out = {}
        for o, r, const, shift, zl, zh in (zs if part is None else part):
            z = Signal(signed(bits_for_range(zl, zh, signed=True)), name=f"z{o}_{r}")
            full = (as_signed(v) + Const(const)) if tm.sign > 0 else (Const(const) - as_signed(v))
            # Z = rhu(Σ Aq·x + Cq·2^N, z_shift), the rounding half in the constant
            m.d.comb += z.eq(full >> shift if shift else full)
            out[f"z{o}_{r}"] = z
        return out

    # Z = Σ + const: the chain starts where both can be non-zero (no constant: wiring)
    tzc = [(c & -c).bit_length() - 1 for *_, c, _, _, _ in (zs or ()) if c]
    if root.sign < 0:
        # a negation, or the constant minus the sum
        bits = root.width + 1 - min([root.tz] + tzc)
    else:
        bits = root.width + 1 - max(root.tz, min(tzc)) if zs is not None and tzc else 0
    if fans_out(view) and zs is not None and len(zs) > FAN:
        # a kept copy of the sum for every FAN consequents: the nets from the sum to the
        # rules' Z (their shared bits are the sum's) stay within a group of rules
        plain_finish = finish
        groups = -(-len(zs) // FAN)

        def fan(m, state):
            values, ts = terms(state) if not levels else (state["v"], state["v_t"])
            return {f"v{g}": values[0] for g in range(groups)}

        def finish(m, state):
            out = {}
            for g in range(groups):
                part = zs[g * FAN:(g + 1) * FAN]
                sub = {"v": [state[f"v{g}"]], "v_t": [root]}
                out.update(plain_finish(m, sub, part))
            return out

        lane.step((("fan",),), fan)
    lane.step(_add_cost(bits), finish)
    return lane


def _tun_consequent_lane(view, o, c, params) -> _Lane:
    """The lane of rule ``c.rule``'s consequent on output o in a retunable core: its fields
    Aq_i (per input) and Cq read from the register bank (:class:`hdl_gen.tunable.Params`),
    the products Aq_i·x_i (multipliers), the levels of the sum with Cq·2^N + half, then
    Z = (...) >> z_shift: state ``{"x0".."x{k-1}"}`` in, ``{"z{o}_{r}"}`` out."""
    from .tunable import coef_fields

    n, k, r = view.n, view.k, c.rule
    out = view.outputs[o]
    fm = view.tunable
    clo, chi = fm.coef_range
    xlo, xhi = -(1 << n), (1 << n) - 1
    corners = (clo * xlo, clo * xhi, chi * xlo, chi * xhi)
    half = 1 << (out.z_shift - 1) if out.z_shift else 0
    terms = [_Term(min(corners), max(corners))] * k + [_Term((clo << n) + half,
                                                              (chi << n) + half)]
    levels = _tree_levels(terms)
    zl, zh = c.z_min, c.z_max
    a_names, c_name = coef_fields(view, o, r)
    name = f"lz{o}_{r}"
    lane = _Lane(f"lin_z{o}_{r}")

    def mul(m, state):
        vals = []
        for i in range(k):
            p = Signal(signed(terms[i].width), name=f"{name}_p{i}")
            # Aq_i·x_i: the field times the input (a multiplier)
            m.d.comb += p.eq(params.get(a_names[i]) * state[f"x{i}"])
            vals.append(p)
        cs = Signal(signed(terms[k].width), name=f"{name}_c")
        # Cq·2^N + the rounding half
        m.d.comb += cs.eq((params.get(c_name) << n) + half)
        vals.append(cs)
        return {"v": vals, "v_t": list(terms)}

    def finish(m, state):
        z = Signal(signed(bits_for_range(zl, zh, signed=True)), name=f"z{o}_{r}")
        v = state["v"][0]
        # Z = rhu(Σ Aq·x + Cq·2^N, z_shift)
        m.d.comb += z.eq(v >> out.z_shift if out.z_shift else v)
        return {f"z{o}_{r}": z}

    lane.step((("mul",),), mul)
    for lv, level in enumerate(levels, start=1):
        def build(m, state, lv=lv):
            values, ts = _tree_level(m, state["v"], state["v_t"], f"{name}_l{lv}")
            new = {"v": values, "v_t": ts}
            return finish(m, new) if lv == len(levels) else new
        lane.step((("add", _chain(level)),), build)
    return lane


def _tun_rule_lane(view, r, nodes, params) -> _Lane:
    """The lane of rule r's weighted strength in a retunable core: the strength as
    :func:`_rule_lane` builds it, then O_r = (s_r·W_r) << shift with W_r the weight field
    read from the register bank (a multiplier); a rule without antecedents O_r = W_r <<
    (M + shift). State ``{"t0" ..}`` in (nothing without antecedents), ``{"o"}`` out."""
    from .general_view import _o_max
    from .tunable import weight_field

    rule = view.rules[r]
    plain = dataclasses.replace(view, rules=tuple(dataclasses.replace(x, weight=None, shift=0)
                                                  for x in view.rules), tunable=None)
    lane = _rule_lane(plain, r, nodes) if rule.terms else _Lane(f"o{r}")
    width = bits_for_range(0, _o_max(view, r), signed=False)

    def weight(m, state):
        osig = Signal(unsigned(width), name=f"o{r}_w")
        w = params.get(weight_field(view, r))
        if "o" in state:
            # O_r = (s_r·W_r) << shift, exact at So bits
            m.d.comb += osig.eq((state["o"] * w) << rule.shift)
        else:
            m.d.comb += osig.eq(w << (rule.s_frac + rule.shift))
        return {"o": osig}

    lane.step((("mul",),), weight)
    return lane


def _mfm_lanes(view, params=None):
    """``(lanes, used MFs, consequent keys)`` of the MFM."""

    used = sorted({(i, j) for r in view.rules for i, j, _ in r.terms})
    lanes = [_mf_lane(view, i, j, params) for i, j in used]
    if view.tunable is not None:
        # one lane per consequent: its coefficients are fields, not constants
        lanes += [_tun_consequent_lane(view, o, c, params)
                  for o, out in enumerate(view.outputs) for c in out.consequents]
        return lanes, used, []
    groups = {}
    for o, out in enumerate(view.outputs):
        half = 1 << (out.z_shift - 1) if out.z_shift else 0
        for c in out.consequents:
            if not any(c.aq):
                continue
            zl, zh = c.z_min, c.z_max
            groups.setdefault(tuple(c.aq), []).append(
                (o, c.rule, (c.cq << view.n) + half, out.z_shift, zl, zh))
    keys = sorted(groups)
    lanes += [_consequent_lane(view, key, groups[key]) for key in keys]
    return lanes, used, keys


def tile_bits(target) -> int | None:
    """The tile of a multiplier operand on ``target``: :data:`TILE` bits on ECP5 (its
    MULT18X18D), None elsewhere (no tiles: one product each, a DSP48E1 takes 25 x 18)."""
    return TILE if target == "ecp5" else None


#: Readers of one kept copy where the machine spreads a fan-out (:func:`fans_out`).
FAN = 8


def fans_out(view) -> bool:
    """Whether the dense machine of ``view`` spreads its fan-outs over register copies: laid
    out for ECP5 with registered multipliers (``view.dsp``) and at least one hard O·Z product,
    not retunable. Its rules, each beside its own multipliers, lie across the die; the nets
    of a value that many of them read are then the slowest of the design (measured: 12.7 ns
    routing from one Z register to 49 multipliers, 5.0 ns from a degree to its rules'
    comparisons). So every rule starts with its own copy of its degrees (a step ``("fan",)``,
    kept), and every Z keeps one register per rule in each cut up to its multipliers (the
    bits that rules share are otherwise one flip-flop: Yosys merges equal registers)."""
    if view.dsp != "ecp5" or view.tunable is not None:
        return False
    return any(any(c.aq) and view.rules[c.rule].terms
               for out in view.outputs for c in out.consequents)


def fabric_products(view, products) -> bool:
    """Whether the dense machine of ``view`` with ``products`` has the cut ``wm_o``: where it
    spreads its fan-outs (:func:`fans_out`) and has registered multipliers. A MULT18X18D's
    output pins are far from the fabric (measured on the all-rule machine: 4.6 ns of net from
    P to the first adder of the products' tree), so the products may be registered in the
    fabric first; the placer enables the cut where the clock needs it. The active machine has
    no such cut (measured with it, placed for 200 MHz: 132.2 MHz, limited by a strength
    comparison, against 159.7 without it)."""
    return fans_out(view) and len(wm_cuts(view, None, products)) > 2


def laid_out(view, target):
    """``view`` laid out for ``target`` (None: no layout choice): the multiplier tiles of
    :func:`tile_bits` and, on a target of :data:`hdl_gen.dsp.TARGETS`, the registered
    multipliers (``view.dsp``)."""
    from .dsp import TARGETS as DSP_TARGETS

    return dataclasses.replace(view, tile=tile_bits(target),
                               dsp=target if target in DSP_TARGETS else None)


def wm_cuts(view, mach, products=None) -> tuple:
    """The cuts from the OM to the products: ``("wm_in", "wm")``, or, when ``view`` has
    registered multipliers and ``mach`` a hard O·Z product, one per register level of
    :class:`hdl_gen.dsp.RegisteredMultiplier` (``wm_in``, ``wm_p``, ``wm`` for its latency
    of 3)."""
    from .dsp import LATENCY

    products = mach.products if products is None else products
    if view.dsp is None or not any(pr.kind == "mul" for pr in products):
        return ("wm_in", "wm")
    inner = LATENCY - 2
    return ("wm_in",) + (("wm_p",) if inner == 1 else
                         tuple(f"wm_p{j}" for j in range(1, inner + 1))) + ("wm",)


def _tiles(width, signed_, tile=TILE) -> list:
    """``[(lo, hi, signed), ...]``: ``tile``-bit unsigned tiles of a value of ``width`` bits,
    the top one signed (up to ``tile`` + 1 bits) when the value is; one tile when ``tile`` is
    None."""
    if tile is None:
        return [(0, width, signed_)]
    out = []
    lo = 0
    while True:
        rest = width - lo
        if rest <= (tile + 1 if signed_ else tile):
            out.append((lo, width, signed_))
            return out
        out.append((lo, lo + tile, False))
        lo += tile


def _tile_range(lo, hi, sgn, vlo, vhi) -> tuple:
    w = hi - lo
    if sgn:
        return max(-(1 << (w - 1)), vlo >> lo), min((1 << (w - 1)) - 1, vhi >> lo)
    return 0, min((1 << w) - 1, max(0, vhi >> lo) if vlo >= 0 else (1 << w) - 1)


def _tile_products(a_rng, a_w, a_s, b_rng, b_w, b_s, tile=TILE) -> list:
    """``[(a tile, b tile, shift, _Term)]`` of the product of two values by tiles."""
    out = []
    for alo, ahi, asg in _tiles(a_w, a_s, tile):
        ta = _tile_range(alo, ahi, asg, *a_rng)
        for blo, bhi, bsg in _tiles(b_w, b_s, tile):
            tb = _tile_range(blo, bhi, bsg, *b_rng)
            corners = [x * y for x in ta for y in tb]
            out.append(((alo, ahi, asg), (blo, bhi, bsg), alo + blo,
                        _Term(min(corners) << (alo + blo), max(corners) << (alo + blo))))
    return out


def _slice(v, lo, hi, sgn):
    s = v[lo:hi]
    return s.as_signed() if sgn else s


def _shared(nodes, key, make):
    """The node of ``nodes`` under ``key`` (a tuple of an operation and the objects it reads),
    made by ``make()`` the first time: rules that read the same values share it."""
    ident = (key[0],) + tuple(id(v) for v in key[1:])
    got = nodes.get(ident)
    if got is None:
        # the operands are kept with the node, so that their ids stay theirs
        got = nodes[ident] = (make(), key)
    return got[0]


def _min_max_steps(lane, rule, r, p, M, one, nodes) -> None:
    """The steps of rule r's min (max) tree over its p degrees (state ``{"t0" ..}`` in,
    ``{"v": [strength]}`` out), each level in two steps, a cut between them: the comparisons,
    then the multiplexers they drive."""
    levels = _tree_levels([_Term(0, one)] * p)
    for lv in range(1, len(levels) + 1):
        def compare(m, state, lv=lv):
            cur = state["v"] if lv > 1 else [state[f"t{q}"] for q in range(p)]
            lts = []
            for k in range(0, len(cur) - 1, 2):
                a, b = cur[k], cur[k + 1]

                # (an expression, not a signal: without a cut after it the Verilog is
                # that of the comparison inside the multiplexer)
                lts.append(_shared(nodes, ("lt", a, b), lambda a=a, b=b: a < b))
            return {"v": cur, "lt": lts}

        def select(m, state, lv=lv):
            cur, lts = state["v"], state["lt"]
            nxt = []
            for k in range(0, len(cur) - 1, 2):
                a, b, lt = cur[k], cur[k + 1], lts[k // 2]

                def make(a=a, b=b, lt=lt, k=k):
                    node = Signal(unsigned(M + 1), name=f"o{r}_l{lv}_{k // 2}")
                    m.d.comb += node.eq(Mux(lt, a, b) if rule.op == "min" else
                                        Mux(lt, b, a))
                    return node
                nxt.append(_shared(nodes, (rule.op, a, b), make))
            if len(cur) % 2:
                nxt.append(cur[-1])
            return {"v": nxt}

        lane.step((("cmp", M + 2),), compare)
        lane.step((("lut", 1),), select)


def _rule_lane(view, r, nodes=None, *, copy=False) -> _Lane | None:
    """The lane of rule r's strength: state ``{"t0" .. "t{p−1}"}`` (its antecedents' degrees)
    in, ``{"o"}`` out; None for a rule without antecedent (a constant O).

    ``nodes`` (a dict shared by the lanes of one machine) holds the negations and the min/max
    nodes built so far: a node is keyed by the values it reads, so that every rule with the
    same antecedents on a group of inputs reads the same node while no cut separates them (a
    full grid of 3^8 rules needs 6,759 nodes instead of 45,927). ``copy``: the lane starts
    with its own copy of its degrees (:func:`fans_out`)."""
    nodes = {} if nodes is None else nodes
    rule = view.rules[r]
    if not rule.terms:
        return None
    M, So = view.m, view.so
    one = view.one
    p = len(rule.terms)
    lane = _Lane(f"o{r}")
    if copy:
        # the rule's own copy of its degrees (a kept register beside its logic), so that a
        # degree read by many rules is a net to its copies, not to every rule's comparison
        lane.step((("fan",),), lambda m, state: dict(state))
    if any(neg for _, _, neg in rule.terms):
        def negate(m, state):
            out = dict(state)
            for q, (_, _, neg) in enumerate(rule.terms):
                if neg:
                    def make(q=q):
                        nm = Signal(unsigned(M + 1), name=f"o{r}_n{q}")
                        # negation: 2^M − μ
                        m.d.comb += nm.eq(Const(one, M + 2) - state[f"t{q}"])
                        return nm
                    out[f"t{q}"] = _shared(nodes, ("neg", state[f"t{q}"]), make)
            return out

        lane.step((("add", M + 2),), negate)
    if rule.op == "prod":
        _prod_steps(lane, view, r, p)
        key = "s" if p > 1 else "t0"
    else:
        _min_max_steps(lane, rule, r, p, M, one, nodes)
        key = "v" if p > 1 else "t0"

    def strength(state):
        v = state[key]
        return v[0] if isinstance(v, list) else v

    w = rule.weight
    digits = csd_digits(w) if w is not None else ()
    levels = _tree_levels([tm for _, tm in _shift_terms(0, 1 << rule.s_frac, w)]) \
        if len(digits) > 1 else []
    for lv, level in enumerate(levels, start=1):
        def build(m, state, lv=lv):
            if lv == 1:
                s = as_signed(strength(state))
                values = [s << sh for sh, _ in digits]
                ts = [tm for _, tm in _shift_terms(0, 1 << rule.s_frac, w)]
            else:
                values, ts = state["w"], state["w_t"]
            values, ts = _tree_level(m, values, ts, f"o{r}_w{lv}")
            out = {"w": values, "w_t": ts}
            return finish(m, out) if lv == len(levels) else out

        lane.step((("add", max(t.width for t in level)),), build)

    def finish(m, state):
        osig = Signal(unsigned(So + 1), name=f"o{r}")
        if "w" in state:
            v, tm = state["w"][0], state["w_t"][0]
            sw = v if tm.sign > 0 else -as_signed(v)
        elif digits:
            sw = as_signed(strength(state)) << digits[0][0]      # W a power of two
        else:
            sw = strength(state)
        # O_r = (s_r·W) << shift, exact at So bits
        m.d.comb += osig.eq(sw << rule.shift if rule.shift else sw)
        return {"o": osig}

    if not levels:
        if lane.steps:
            cost, last = lane.steps[-1]
            lane.steps[-1] = (cost, lambda m, state, last=last: finish(m, last(m, state)))
        else:
            lane.step((), finish)
    return lane


def _prod_steps(lane, view, r, p):
    """The steps of a ``prod`` strength s = t_0·t_1···t_{p−1}, exact: per product a register
    in front of its multipliers (the net to their sites), the 17-bit tiles' products, the
    levels of their sum."""
    M = view.m
    one = view.one
    s_w, s_hi = M + 1, one
    for j in range(1, p):
        prods = _tile_products((0, s_hi), s_w, False, (0, one), M + 1, False, view.tile)
        levels = _tree_levels([tm for *_, tm in prods])

        def route(m, state, j=j):
            return dict(state, s=state["t0"]) if j == 1 else dict(state)

        lane.step((("route",),), route)

        def mul(m, state, j=j, prods=prods, levels=levels):
            values = []
            for k, (ta, tb, shift, tm) in enumerate(prods):
                pp = Signal(signed(tm.width), name=f"o{r}_p{j}_{k}")
                # a tile product (one hard multiplier)
                m.d.comb += pp.eq((_slice(state["s"], *ta) * _slice(state[f"t{j}"], *tb))
                                  << shift)
                values.append(pp)
            rest = {f"t{q}": state[f"t{q}"] for q in range(j + 1, p)}
            if not levels:
                return {"s": values[0], **rest}
            return {"pp": values, "pp_t": [tm for *_, tm in prods], **rest}

        lane.step((("mul",),), mul)
        for lv, level in enumerate(levels, start=1):
            def build(m, state, j=j, lv=lv, last=lv == len(levels)):
                values, ts = _tree_level(m, state["pp"], state["pp_t"], f"o{r}_p{j}_l{lv}")
                rest = {k: v for k, v in state.items() if k[0] == "t"}
                return {"s": values[0], **rest} if last else {"pp": values, "pp_t": ts, **rest}

            lane.step((("add", max(t.width for t in level)),), build)
        s_w, s_hi = (j + 1) * M + 1, one ** (j + 1)


# -- the machine: lanes and sums ------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class _Product:
    """One term O·Z of output ``o``: ``oid`` names O (a rule, or an active cell), ``zname``
    the Z signal; ``kind`` ``"mul"`` (O and Z variable), ``"z"`` (Z the constant ``zl``),
    ``"o"`` (O the constant ``om``), ``"const"``; O in [0, om], Z in [zl, zh]."""

    o: int
    oid: int
    zname: str
    kind: str
    om: int
    zl: int
    zh: int


@dataclasses.dataclass(frozen=True)
class _Machine:
    """A machine as the placer and the builder see it: its MFM and OM lanes, its products, its
    DEN trees (``dens``: per DEN the oids it sums; ``den_of``: per output the DEN it divides
    by, None for an output no rule drives) and the bound of every O."""

    view: object
    mfm: tuple
    om: tuple
    products: tuple
    dens: tuple
    den_of: tuple
    o_max: dict
    #: the registered multipliers' products registered once more in the fabric (cut
    #: ``wm_o``) before the first adders (:func:`fabric_products`)
    wm_o: bool = False


def _dense(view, params=None) -> _Machine:
    """The dense machine of ``view`` (:class:`hdl_gen.general.GeneralTSFIM`); ``params`` the
    register bank's parameters of a retunable core (:class:`hdl_gen.tunable.Params`, needed
    to build it; None to describe it)."""

    mfm, _, _ = _mfm_lanes(view, params)
    nodes = {}
    if view.tunable is not None:
        rules = tuple(_tun_rule_lane(view, r, nodes, params) for r in range(len(view.rules)))
    else:
        copy = fans_out(view)
        rules = tuple(_rule_lane(view, r, nodes, copy=copy) for r in range(len(view.rules)))
    products = []
    for o, outp in enumerate(view.outputs):
        for c in outp.consequents:
            zvar = any(c.aq) or view.tunable is not None
            ovar = bool(view.rules[c.rule].terms) or view.tunable is not None
            kind = "mul" if zvar and ovar else "z" if ovar else "o" if zvar else "const"
            zl, zh = c.z_min, c.z_max
            products.append(_Product(o, c.rule, f"z{o}_{c.rule}", kind, _o_max(view, c.rule),
                                     zl, zh))
    dens, den_of = [], []
    for out in view.outputs:
        key = tuple(c.rule for c in out.consequents)
        if key and key not in dens:
            dens.append(key)
        den_of.append(dens.index(key) if key else None)
    return _Machine(view=view, mfm=tuple(mfm), om=tuple(x for x in rules if x is not None),
                    products=tuple(products), dens=tuple(dens), den_of=tuple(den_of),
                    o_max={r: _o_max(view, r) for r in range(len(view.rules))},
                    wm_o=fabric_products(view, products))


def _num_terms(mach) -> dict:
    """Per output: the list of ``(source, _Term)`` of its NUM tree, source
    ``("pp", product, ta, tb, shift)`` (a tile product), ``("oz", product, shift)`` (O << shift,
    a digit of a constant Z), ``("zo", product, shift)`` (Z << shift, a digit of a constant O)
    or ``("c", value)``."""
    so = {}
    for pr in mach.products:
        terms = so.setdefault(pr.o, [])
        if pr.kind == "mul":
            zw = bits_for_range(pr.zl, pr.zh, signed=True)
            # O's bits: So + 1, or what a weight field lets it reach
            ow = (mach.view.so + 1 if mach.view.tunable is None
                  else bits_for_range(0, pr.om, signed=False))
            for ta, tb, shift, tm in _tile_products((0, pr.om), ow, False,
                                                    (pr.zl, pr.zh), zw, True, mach.view.tile):
                terms.append((("pp", pr, ta, tb, shift), tm))
        elif pr.kind == "z":
            terms += [(("oz", pr, sh), tm) for sh, tm in _shift_terms(0, pr.om, pr.zl)]
        elif pr.kind == "o":
            terms += [(("zo", pr, sh), tm) for sh, tm in _shift_terms(pr.zl, pr.zh, pr.om)]
        else:
            terms.append((("c", pr.om * pr.zl), _Term(pr.om * pr.zl, pr.om * pr.zl)))
    for o, outp in enumerate(mach.view.outputs):
        if outp.consequents and not any(tm.sign > 0 for _, tm in so.get(o, ())):
            # a zero of positive sign: the root is then positive (no negation after the tree)
            so[o] = [(("c", 0), _Term(0, 0))] + so.get(o, [])
    return so


def _trees(mach) -> list:
    """The levels of every adder tree (NUM, then DEN for wtaver)."""
    trees = [_tree_levels([tm for _, tm in terms]) for terms in _num_terms(mach).values()]
    if mach.view.defuzz == "wtaver":
        trees += [_tree_levels([_Term(0, mach.o_max[r]) for r in key]) for key in mach.dens]
    return trees


def _tree_depth(mach) -> int:
    return max([len(levels) for levels in _trees(mach)] + [1])


# -- the active-rule machine ----------------------------------------------------------------

def _carrying(lane, prefix) -> _Lane:
    """``lane`` with every step passing the state entries named ``prefix…`` on unchanged."""
    out = _Lane(lane.name)
    for cost, build in lane.steps:
        def run(m, state, build=build):
            kept = {k: v for k, v in state.items() if k.startswith(prefix)}
            return dict(build(m, state), **kept)
        out.step(cost, run)
    return out


def _mu_segments(view) -> bool:
    """The active machine finds its segments from the degrees (``--tunable all``: the
    breakpoints are fields, the bounds of :func:`_seg_lane` are not constants)."""
    return view.tunable is not None and view.tunable.m is not None


def _segments_from_degrees(m, top, mus) -> dict:
    """``{"seg{g}"}``: per grid input g of three MFs or more, j = min(the first MF with a
    non-zero degree, F - 2) (F - 2 when none is non-zero): under the active-rule
    precondition every non-zero MF at x is then MF j or j + 1 (the first non-zero one is j,
    or, when it is the last MF, j + 1). A priority encoder on the degrees, at the start of
    OM (the loaded controller's precondition is checked by golden eval/regmap --for)."""
    grid = top.grid
    out = {}
    for g, b in enumerate(top._seg_bits):
        if not b:
            continue
        i, f = grid.inputs[g], grid.counts[g]
        seg = Signal(range(f - 1), name=f"seg{g}")
        value = Const(f - 2, seg.shape())
        for j in reversed(range(f - 1)):
            value = Mux(mus[f"m{i}_{j}"] != 0, j, value)
        m.d.comb += seg.eq(value)
        out[f"seg{g}"] = seg
    return out


def _seg_lane(top, g) -> _Lane:
    """The segment finder of grid input g: state ``{"x"}`` in, ``{"seg"}`` out. With the bounds
    in ascending order (the pair of the highest bound x reaches): the comparisons side by side
    (a thermometer code), then the pair as an OR of the one-hot decoded values; else a chain of
    comparisons from the lowest bound up."""
    from .timing import log4

    pairs = top.grid.pairs[g]
    n = top.view.n
    bounds, values = list(pairs.bounds), list(pairs.values)
    lane = _Lane(f"seg{g}")
    shape = range(pairs.count - 1)

    def chain(m, state):
        seg = Signal(shape, name=f"seg{g}")
        value = Const(values[0], seg.shape())
        for b, v in zip(bounds, values[1:]):
            # from the lowest bound up: x >= b puts x at pair v or beyond
            value = Mux(state["x"] >= Const(b, signed(n + 1)), v, value)
        m.d.comb += seg.eq(value)
        return {"seg": seg}

    if bounds != sorted(set(bounds)):
        lane.step((("add", n + 2), ("lut", len(bounds))), chain)
        return lane

    def compare(m, state):
        code = Signal(len(bounds), name=f"seg{g}_code")
        m.d.comb += code.eq(Cat(*(state["x"] >= Const(b, signed(n + 1)) for b in bounds)))
        return {"code": code}

    def decode(m, state):
        code = state["code"]
        seg = Signal(shape, name=f"seg{g}")
        # the highest bound reached: bit k set and bit k + 1 clear (none: the first pair)
        hot = [~code[0]] + [code[k] & ~code[k + 1] for k in range(len(bounds) - 1)] + \
              [code[-1]]
        m.d.comb += seg.eq(_or_all([Mux(h, Const(v, seg.shape()), 0)
                                    for h, v in zip(hot, values)]))
        return {"seg": seg}

    lane.step((("add", n + 2),), compare)
    lane.step((("lut", log4(len(bounds) + 1) + 1),), decode)
    return lane


def _or_all(values):
    out = values[0]
    for v in values[1:]:
        out = out | v
    return out


def _addr(state, segs):
    return Cat(*(state[f"seg{g}"] for g in segs)) if segs else None


def _pick(state, segs, entries):

    return select(_addr(state, segs), entries) if segs else entries[0]


def _pick_low(state, segs, entries, bits, key) -> dict:
    """The first stage of :func:`_pick` split at address bit ``bits`` (:func:`select_low`), as
    state: the variable partial results under ``key`` (registered at a cut), the constant ones
    under ``key + "_t"`` (wiring, never registered)."""
    parts = select_low(_addr(state, segs), entries, bits) if segs else [entries[0]]
    return {key: [v for v in parts if not isinstance(v, int)],
            key + "_t": [v if isinstance(v, int) else None for v in parts]}


def _pick_high(state, segs, bits, key):
    """The second stage: the entry of :func:`_pick` from the partial results of
    :func:`_pick_low` under ``key``."""
    it = iter(state[key])
    parts = [next(it) if v is None else v for v in state[key + "_t"]]
    return select(_addr(state, segs), parts, low=bits) if segs else parts[0]


def _cell_lane(top, cell, nodes) -> _Lane:
    """The strength of an active cell: the two degrees of each grid input selected by its
    segment, the min tree or the prod chain, the weights of the candidate rules and their
    selection: state ``{"m{i}_{j}", "seg{g}"}`` in, ``{"o", "seg{g}"}`` out. ``nodes``: the
    selected degrees and min nodes shared between the cells (:func:`_rule_lane`)."""
    view, grid = top.view, top.grid
    segs = [g for g, b in enumerate(top._seg_bits) if b]
    bits = top._cells[cell]
    p = len(bits)
    lane = _Lane(f"c{cell}")

    def select(m, state):
        out = {}
        for g, (i, f) in enumerate(zip(grid.inputs, grid.counts)):
            c = bits[g]
            if g in segs:
                mus = [state[f"m{i}_{j + c}"] for j in range(f - 1)]

                def make(g=g, c=c, mus=mus):
                    d = Signal(unsigned(view.m + 1), name=f"d{g}_{c}")
                    # μ_{g, j + c}, j the segment index
                    m.d.comb += d.eq(_pick(state, [g], mus))
                    return d
                out[f"t{g}"] = _shared(nodes, ("sel", state[f"seg{g}"], *mus), make)
            else:
                out[f"t{g}"] = state[f"m{i}_{c}"]
        return out

    lane.step((("lut", max(top._seg_bits + (1,))),), select)
    rule0 = dataclasses.replace(view.rules[top._cell_rules[cell][0]], weight=None, shift=0,
                                terms=tuple((g, 0, False) for g in range(p)))
    fake = dataclasses.replace(view, rules=(rule0,))
    inner = _rule_lane(fake, 0, nodes)
    for cost, build in inner.steps:
        lane.step(cost, build)
    lane.steps[-1] = (lane.steps[-1][0], _keep_strength(lane.steps[-1][1]))
    rules = top._cell_rules[cell]
    weights = sorted({(view.rules[r].weight or 1, view.rules[r].shift) for r in rules})
    if weights != [(1, 0)]:
        smax = 1 << view.rules[rules[0]].s_frac
        trees = {ws: (_shift_terms(0, smax, ws[0]),
                      _tree_levels([tm for _, tm in _shift_terms(0, smax, ws[0])]))
                 for ws in weights}
        depth = max(len(levels) for _, levels in trees.values())
        for lv in range(1, depth + 1):
            width = max((max(t.width for t in levels[lv - 1]) for _, levels in trees.values()
                         if lv <= len(levels)), default=1)

            def build(m, state, lv=lv):
                out = {}
                for k, (ws, (digits, levels)) in enumerate(trees.items()):
                    if lv == 1:
                        sv = as_signed(state["strength"])
                        values, ts = [sv << sh for sh, _ in digits], [t for _, t in digits]
                    else:
                        values, ts = state[f"w{k}"], state[f"w{k}_t"]
                    if len(values) > 1:
                        values, ts = _tree_level(m, values, ts, f"c{cell}_w{k}_l{lv}")
                    out[f"w{k}"], out[f"w{k}_t"] = values, ts
                return out

            lane.step((("add", width),), build)

    def finish(m, state):
        osig = Signal(unsigned(view.so + 1), name=f"o_c{cell}")
        if weights == [(1, 0)]:
            m.d.comb += osig.eq(state["strength"])
            return {"o": osig}
        each = {}
        for k, ws in enumerate(trees):
            if f"w{k}" in state:
                v, tm = state[f"w{k}"][0], state[f"w{k}_t"][0]
            else:
                # every W a power of two: wiring
                (sh, tm), = trees[ws][0]
                v = as_signed(state["strength"]) << sh
            sig = Signal(unsigned(view.so + 1), name=f"o_c{cell}_w{k}")
            # (s·W) << shift, exact at So bits
            m.d.comb += sig.eq((v if tm.sign > 0 else -as_signed(v)) << ws[1])
            each[ws] = sig
        # O = (s·W) << shift of the cell's rule: the weighted strengths selected
        m.d.comb += osig.eq(_pick(state, segs, [each[view.rules[r].weight or 1,
                                                     view.rules[r].shift] for r in rules]))
        return {"o": osig}

    # the weighted strengths selected (none to select when every weight is 1)
    lane.step((("lut", max(1, sum(top._seg_bits))),) if weights != [(1, 0)] else (), finish)
    return _carrying(lane, "seg")


def _tun_cell_lane(top, cell, nodes, params) -> _Lane:
    """The weighted strength of an active cell in a retunable core: the strength as
    :func:`_cell_lane` builds it, then the weight fields of the candidate rules selected by
    the segments and O = (s·W) << shift (a multiplier): state ``{"m{i}_{j}", "seg{g}"}`` in,
    ``{"o", "seg{g}"}`` out."""
    from .tunable import weight_field

    view = top.view
    segs = [g for g, b in enumerate(top._seg_bits) if b]
    plain = dataclasses.replace(view, rules=tuple(dataclasses.replace(x, weight=None, shift=0)
                                                  for x in view.rules), tunable=None)
    inner = _cell_lane(_ViewOf(top, plain), cell, nodes)
    lane = _Lane(f"c{cell}")
    for cost, build in inner.steps:
        lane.step(cost, build)
    rules = top._cell_rules[cell]
    shift = view.rules[rules[0]].shift
    width = bits_for_range(0, top._o_max(cell), signed=False)

    def pick(m, state):
        fields = {r: params.get(weight_field(view, r)) for r in sorted(set(rules))}
        w = Signal(unsigned(view.tunable.weight_width), name=f"w_c{cell}")
        # the weight field of the cell's rule, selected by the segments
        m.d.comb += w.eq(_pick(state, segs, [fields[r] for r in rules]))
        return {"o": state["o"], "w": w}

    def weight(m, state):
        osig = Signal(unsigned(width), name=f"o_c{cell}_w")
        # O = (s·W) << shift, exact at So bits
        m.d.comb += osig.eq((state["o"] * state["w"]) << shift)
        return {"o": osig}

    lane.step((("lut", max(1, sum(top._seg_bits))),), pick)
    lane.step((("mul",),), weight)
    return _carrying(lane, "seg")


class _ViewOf:
    """An active machine ``top`` seen with another view (its other attributes its own)."""

    def __init__(self, top, view):
        self._top, self.view = top, view

    def __getattr__(self, name):
        return getattr(self._top, name)


def _tun_z_lane(top, o, cell, params) -> _Lane:
    """Z of output o in an active cell of a retunable core: the coefficient fields of the
    candidate rules selected by the segments, the products Aq_i·x_i (multipliers), the sum
    with Cq·2^N + half, the shift: state ``{"x…", "seg{g}"}`` in, ``{"z"}`` out."""
    from .tunable import coef_fields

    view = top.view
    n, k = view.n, view.k
    out = view.outputs[o]
    segs = [g for g, b in enumerate(top._seg_bits) if b]
    rules = top._cell_rules[cell]
    fm = view.tunable
    clo, chi = fm.coef_range
    xlo, xhi = -(1 << n), (1 << n) - 1
    corners = (clo * xlo, clo * xhi, chi * xlo, chi * xhi)
    half = 1 << (out.z_shift - 1) if out.z_shift else 0
    terms = [_Term(min(corners), max(corners))] * k + [_Term((clo << n) + half,
                                                              (chi << n) + half)]
    levels = _tree_levels(terms)
    zl, zh, _ = top._z_range(o, cell)
    name = f"z{o}_c{cell}"
    lane = _Lane(name)

    def pick(m, state):
        out_ = {f"x{i}": state[f"x{i}"] for i in range(k)}
        names = {r: coef_fields(view, o, r) for r in sorted(set(rules))}
        for i in range(k):
            got = {r: params.get(names[r][0][i]) for r in names}
            a = Signal(signed(fm.coef_width), name=f"{name}_a{i}")
            # the cell's rule's Aq_i, selected by the segments
            m.d.comb += a.eq(_pick(state, segs, [got[r] for r in rules]))
            out_[f"a{i}"] = a
        got = {r: params.get(names[r][1]) for r in names}
        c = Signal(signed(fm.coef_width), name=f"{name}_cq")
        m.d.comb += c.eq(_pick(state, segs, [got[r] for r in rules]))
        out_["c"] = c
        return out_

    def mul(m, state):
        vals = []
        for i in range(k):
            p = Signal(signed(terms[i].width), name=f"{name}_p{i}")
            # Aq_i·x_i (a multiplier)
            m.d.comb += p.eq(state[f"a{i}"] * state[f"x{i}"])
            vals.append(p)
        cs = Signal(signed(terms[k].width), name=f"{name}_k")
        m.d.comb += cs.eq((state["c"] << n) + half)
        vals.append(cs)
        return {"v": vals, "v_t": list(terms)}

    def finish(m, state):
        z = Signal(signed(bits_for_range(zl, zh, signed=True)), name=name)
        v = state["v"][0]
        # Z = rhu(Σ Aq·x + Cq·2^N, z_shift)
        m.d.comb += z.eq(v >> out.z_shift if out.z_shift else v)
        return {"z": z}

    lane.step((("lut", max(1, sum(top._seg_bits))),), pick)
    lane.step((("mul",),), mul)
    for lv, level in enumerate(levels, start=1):
        def build(m, state, lv=lv):
            values, ts = _tree_level(m, state["v"], state["v_t"], f"{name}_l{lv}")
            new = {"v": values, "v_t": ts}
            return finish(m, new) if lv == len(levels) else new
        lane.step((("add", _chain(level)),), build)
    return lane


def _keep_strength(build):
    """The last step of a strength lane, its result renamed ``strength``."""
    def run(m, state):
        out = build(m, state)
        return {"strength": out["o"]}
    return run


def _z_lane(top, o, cell) -> _Lane:
    """Z of output o in an active cell: the candidate rules' linear parts and constants
    selected by the segments: state ``{"lin…", "seg{g}"}`` in, ``{"z"}`` out."""
    view = top.view
    out = view.outputs[o]
    segs = [g for g, b in enumerate(top._seg_bits) if b]
    cons = {c.rule: c for c in out.consequents}
    rules = top._cell_rules[cell]
    zl, zh, _ = top._z_range(o, cell)
    consts_only = top._z_consts(o, cell)
    half = 1 << (out.z_shift - 1) if out.z_shift else 0
    lane = _Lane(f"z{o}_c{cell}")
    wz = bits_for_range(zl, zh, signed=True)
    # the selection in two stages (a cut between them): the low address bits, the high ones
    lo_bits = sum(top._seg_bits) // 2
    lins = consts = None
    if consts_only is None:
        lins = [_lin_name(cons[r].aq) for r in rules]
        consts = [(cons[r].cq << view.n) + half for r in rules]

    def select_low(m, state):
        out = {k: v for k, v in state.items() if k.startswith("seg")}
        if consts_only is not None:
            return dict(out, **_pick_low(state, segs, consts_only, lo_bits, "zp"))
        values = [state.get(k, Const(0, 1)) for k in lins]
        out.update(_pick_low(state, segs, values, lo_bits, "lp"))
        # the width of the linear parts (wiring, never registered)
        out["lw_t"] = max(len(v) for v in values)
        return dict(out, **_pick_low(state, segs, consts, lo_bits, "cp"))

    def select(m, state):
        if consts_only is not None:
            z = Signal(signed(wz), name=f"z{o}_c{cell}")
            # the rules' Z are constants, selected
            m.d.comb += z.eq(_pick_high(state, segs, lo_bits, "zp"))
            return {"z": z}
        lin = Signal(signed(state["lw_t"] + 1), name=f"z{o}_c{cell}_lin")
        const = Signal(signed(max(c.bit_length() for c in consts) + 2), name=f"z{o}_c{cell}_c")
        # the cell's rule: its linear part and its constant, selected by the segments
        m.d.comb += [lin.eq(_pick_high(state, segs, lo_bits, "lp")),
                     const.eq(_pick_high(state, segs, lo_bits, "cp"))]
        return {"lin": lin, "c": const}

    def total(m, state):
        if "z" in state:
            return state
        z = Signal(signed(wz), name=f"z{o}_c{cell}")
        full = state["lin"] + state["c"]
        # Z = rhu(Σ Aq·x + Cq·2^N, z_shift), the rounding half in the constant
        m.d.comb += z.eq(full >> out.z_shift if out.z_shift else full)
        return {"z": z}

    lane.step((("lut", max(1, lo_bits)),), select_low)
    lane.step((("lut", max(1, sum(top._seg_bits) - lo_bits)),), select)
    lane.step((("add", wz + out.z_shift + 1),), total)
    return lane


def _lin_name(aq) -> str:
    return "lin_" + "_".join((f"m{-a}" if a < 0 else str(a)) for a in aq)


def active_machine(top, params=None) -> _Machine:
    """The description of an active-rule machine ``top``
    (:class:`hdl_gen.general_active.ActiveGeneralTSFIM`); ``params`` the register bank's
    parameters of a retunable one (:class:`hdl_gen.tunable.Params`, needed to build it)."""
    view, grid = top.view, top.grid
    tunable = view.tunable is not None
    used = [(i, j) for i, f in zip(grid.inputs, grid.counts) for j in range(f)]
    mfm = [_mf_lane(view, i, j, params) for i, j in used]
    if not _mu_segments(view):
        mfm += [_seg_lane(top, g) for g, b in enumerate(top._seg_bits) if b]
    keys = sorted({tuple(c.aq) for out in view.outputs for c in out.consequents if any(c.aq)})
    if not tunable:
        mfm += [_consequent_lane(view, key, None) for key in keys]
    ncell = top.cells
    nodes = {}
    om = [_tun_cell_lane(top, c, nodes, params) if tunable else _cell_lane(top, c, nodes)
          for c in range(ncell)]
    products = []
    for o in range(len(view.outputs)):
        for c in range(ncell):
            zl, zh, const = top._z_range(o, c)
            if const is None:
                om.append(_tun_z_lane(top, o, c, params) if tunable else _z_lane(top, o, c))
                products.append(_Product(o, c, f"z{o}_c{c}", "mul", top._o_max(c), zl, zh))
            else:
                products.append(_Product(o, c, "", "z", top._o_max(c), const, const))
    if _mu_segments(view) and any(top._seg_bits):
        # the priority encoder of _segments_from_degrees in front of every OM lane: the
        # degrees' non-zero tests, then the chain of F - 1 multiplexers
        enc = (("add", view.m + 1), ("lut", max(grid.counts) - 1))
        for lane in om:
            if lane.steps:
                cost, build = lane.steps[0]
                lane.steps[0] = (enc + tuple(cost), build)
    return _Machine(view=view, mfm=tuple(mfm), om=tuple(om), products=tuple(products),
                    dens=(tuple(range(ncell)),), den_of=(0,) * len(view.outputs),
                    o_max={c: top._o_max(c) for c in range(ncell)})


def build_active_fine(m, top) -> None:
    """The datapath of the active-rule machine ``top`` with the fine structure, in ``m``."""
    view = top.view
    params = top.params
    mach = active_machine(top, params)
    cut = _cutter(m, top)
    first = {"valid": top.in_valid}
    if params is not None:
        # the bank of the sample's parameters travels with it
        first["bank"] = params.sample_bit(m)
    data = cut("in", {**first, **{f"x{i}": x for i, x in enumerate(top.inputs)}})
    xs = {f"x{i}": data[f"x{i}"] for i in range(view.k)}
    grid_inputs = top.grid.inputs
    states = []
    for lane in mach.mfm:
        if lane.name.startswith("lin_"):
            states.append(dict(xs))
        elif lane.name.startswith("seg"):
            states.append({"x": xs[f"x{grid_inputs[int(lane.name[3:])]}"]})
        else:
            states.append({"x": xs[f"x{_input(lane)}"]})
    carry = {k: data[k] for k in first}
    if params is not None:
        # the inputs, to the consequents' multipliers in OM
        carry.update(xs)
    states, carry = _run(m, mach.mfm, states, _step_names("mfm", mach.mfm), cut, carry,
                         params)
    xs = {k: carry.pop(k) for k in xs if k in carry}
    got = {}
    for lane, state in zip(mach.mfm, states):
        if lane.name.startswith("lin_"):
            got[lane.name] = state["lin"]
        elif lane.name.startswith("seg"):
            got[lane.name] = state["seg"]
        else:
            got["m" + lane.name[2:]] = state["mu"]
    segs = {k: v for k, v in got.items() if k.startswith("seg")}
    mus = {k: v for k, v in got.items() if k[0] == "m"}
    if _mu_segments(view):
        segs = _segments_from_degrees(m, top, mus)
    lins = {k: v for k, v in got.items() if k.startswith("lin_")}
    states = [dict(mus, **segs) if lane.name[0] == "c" else dict(lins, **xs, **segs)
              for lane in mach.om]
    states, carry = _run(m, mach.om, states, _step_names("om", mach.om), cut, carry, params)
    carry.pop("bank", None)
    ovals, zs = {}, {}
    for lane, state in zip(mach.om, states):
        if lane.name[0] == "c":
            ovals[int(lane.name[1:])] = state["o"]
        else:
            zs[lane.name] = state["z"]
    finish_fine(m, top, mach, ovals, dict(carry, **zs), cut)


def _coarse(view, divider="fixed") -> tuple:

    return general_cuts(view, divider)


def fine_cuts(view, machine=None, *, divider="fixed") -> tuple:
    """Every cut point of the general machine of ``view`` (its
    :class:`hdl_gen.general.HWView`; ``machine`` another description of it, the active one's),
    fine ones included, in pipeline order."""
    mach = _dense(view) if machine is None else machine
    coarse = _coarse(view, divider)
    tail = coarse[coarse.index("sum") + 1:-1]
    cuts = ("in",) + _step_names("mfm", mach.mfm) + _step_names("om", mach.om)
    cuts += wm_cuts(view, mach) + (("wm_o",) if mach.wm_o else ())
    cuts += tuple(f"t{k}" for k in range(1, _tree_depth(mach))) + ("sum",)
    cuts += tail
    if view.defuzz == "wtsum":
        cuts += ("round",)
    return cuts + ("out",)


def fine_mode(view, stages, divider="fixed") -> bool:
    """True when ``stages`` enables a cut of the machine of ``view`` that
    :func:`hdl_gen.general.general_cuts` does not list (a placed machine's)."""
    return bool(set(stages) - set(_coarse(view, divider)))


def _tail_segments(view, d, divider="fixed") -> list:
    """``[(cut, ns), ...]`` after ``sum``: the divider's cuts, ``round`` (wtsum) and ``out``."""
    from .quotient import quotient_segments

    coarse = _coarse(view, divider)
    order = coarse[coarse.index("sum") + 1:-1]
    driven = _driven(view)
    if view.defuzz == "wtsum":
        width = max((bits_for_range(*_out_ranges(view, o)[1], signed=True) for o in driven),
                    default=1)
        return [("round", d.add(width + 1)), ("out", d.add(view.n + 3) + d.lut(3))]
    if not driven:
        return [("out", d.lut(1))]
    tail = {}
    for o in driven:
        for c, ns in quotient_segments(_quotient_plan(view, o), divider, d,
                                       steps=_steps(view), target=view.dsp).items():
            tail[c] = max(tail.get(c, 0.0), ns)
    return [(c, tail[c]) for c in order] + [("out", tail["out"])]


def general_segments(plan, target, *, machine=None, divider="fixed"):
    """The general machine's statement for :func:`hdl_gen.timing.place` on ``target``
    (:class:`hdl_gen.timing.Segments`): every cut of :func:`fine_cuts` with the estimated delay
    of the logic it closes; ``in``, ``out`` (and ``wm`` when there is a hard product) always
    enabled, and one fine cut at least (``wm_in``, the registers in front of the multipliers).
    ``machine``: the description of another machine of the plan (the active
    one's, :func:`hdl_gen.general_active.active_general_segments`)."""
    from .timing import Segments, log4, model

    d = model(target)
    view = laid_out(hardware_view(plan), target)
    mach = _dense(view) if machine is None else machine
    cuts = [("in", 0.0)]
    cuts += list(zip(_step_names("mfm", mach.mfm), _step_costs(mach.mfm, d)))
    cuts += list(zip(_step_names("om", mach.om), _step_costs(mach.om, d)))
    muls = any(pr.kind == "mul" for pr in mach.products)
    wms = wm_cuts(view, mach)
    if len(wms) > 2:
        # registered multipliers: the net to their input registers, the multiplication to
        # the pipeline register, the output register (hdl_gen.dsp)
        inner = [d.dsp_mul_ns] + [d.dsp_out_ns] * (len(wms) - 2)
        cuts += [("wm_in", d.dsp_in_ns)] + list(zip(wms[1:], inner))
        if mach.wm_o:
            # the products from the multipliers' output registers to fabric registers
            cuts.append(("wm_o", d.dsp_p_ns))
    else:
        # the net to the multiplier sites; the tiles' products
        cuts += [("wm_in", d.mul_route_ns if muls else 0.0), ("wm", d.mul_ns if muls else 0.0)]
    trees = _trees(mach)
    depth = _tree_depth(mach)
    for lv in range(1, depth + 1):
        ns = max((d.add(max(t.width for t in levels[lv - 1])) for levels in trees
                  if lv <= len(levels)), default=0.0)
        if lv == 1 and len(wms) > 2 and not mach.wm_o:
            # from the multipliers' output registers
            ns += d.dsp_p_ns
        if lv == 1 and view.defuzz == "wtsum":
            # "some rule fired": an OR of every O
            ns = max(ns, d.lut(log4(len(mach.o_max) * (view.so + 1))))
        cuts.append(("sum" if lv == depth else f"t{lv}", ns))
    cuts += _tail_segments(view, d, divider)
    coarse = set(_coarse(view, divider))
    fine = tuple(c for c, _ in cuts if c not in coarse)
    always = ("in",) + (wms if len(wms) > 2 else ("wm",) if muls else ()) + ("out",)
    return Segments(cuts=tuple(cuts), always=always, ensure=((fine, "wm_in"),))


# -- the hardware ---------------------------------------------------------------------------

def build_fine(m, top) -> None:
    """The datapath of the general machine ``top`` (:class:`hdl_gen.general.GeneralTSFIM`)
    with the fine structure, in ``m``."""
    view = top.view
    params = top.params
    mach = _dense(view, params)
    cut = _cutter(m, top)
    # fans_out: every rule's Z in its own registers (kept) up to its multipliers
    kept = _Z_NAME.search if fans_out(view) else None
    first = {"valid": top.in_valid}
    if params is not None:
        # the bank of the sample's parameters travels with it
        first["bank"] = params.sample_bit(m)
    # the inputs' registers: one, or (spread, _lane_inputs) a kept copy per lane
    spread = top._input_copies and fans_out(view) and "in" in top.stages
    data = cut("in", {**first, **({} if spread else
                                  {f"x{i}": x for i, x in enumerate(top.inputs)})})
    xs = None if spread else {f"x{i}": data[f"x{i}"] for i in range(view.k)}
    # MFM: every MF and consequent lane side by side, each with its inputs
    states = _lane_inputs(top, mach, cut, xs)
    states, carry = _run(m, mach.mfm, states, _step_names("mfm", mach.mfm), cut,
                         {k: data[k] for k in first}, params, kept)
    mus, zs = {}, {}
    for lane, state in zip(mach.mfm, states):
        if lane.name.startswith("lin_"):
            zs.update(state)
        else:
            mus[lane.name[2:]] = state["mu"]
    # OM: the rules' strengths, Z beside them
    lanes_of = [r for r in range(len(view.rules))
                if view.rules[r].terms or params is not None]
    states = [{f"t{q}": mus[f"{i}_{j}"] for q, (i, j, _) in enumerate(view.rules[r].terms)}
              for r in lanes_of]
    states, carry = _run(m, mach.om, states, _step_names("om", mach.om), cut,
                         dict(carry, **zs), params, kept)
    it = iter(states)
    ovals = {r: next(it)["o"] if r in lanes_of else None for r in range(len(view.rules))}
    carry.pop("bank", None)
    finish_fine(m, top, mach, ovals, carry, cut)


def _lane_inputs(top, mach, cut, xs) -> list:
    """The first state of every MFM lane of ``mach``: ``{"x": x_i}`` for an MF lane of input
    i, ``{"x0": .., "x1": ..}`` for a consequent lane, from the inputs ``xs`` after the cut
    ``in``. ``xs`` None (``input_copies`` of :class:`hdl_gen.general.GeneralTSFIM`, where the
    machine spreads its fan-outs, :func:`fans_out`, and the cut ``in`` is enabled): every
    lane reads its own copy of each input register, kept
    (``r_in_x<i>_c<j>``, the j-th lane that reads x_i; measured on the Fuzzy-PI of all rules
    placed for 150 MHz on ECP5, the one register ``r_in_x1`` had 3.84 ns of net to its
    lanes across the die)."""
    view = top.view
    reads = [range(view.k) if lane.name.startswith("lin_") else (_input(lane),)
             for lane in mach.mfm]
    if xs is not None:
        return [{f"x{i}": xs[f"x{i}"] for i in ins} if lane.name.startswith("lin_")
                else {"x": xs[f"x{ins[0]}"]} for lane, ins in zip(mach.mfm, reads)]
    count, picks = [0] * view.k, []
    for ins in reads:
        picks.append({i: count[i] for i in ins})
        for i in ins:
            count[i] += 1
    copies = cut("in", {f"x{i}_c{j}": x for i, x in enumerate(top.inputs)
                        for j in range(count[i])}, keep=True)
    return [{f"x{i}": copies[f"x{i}_c{j}"] for i, j in pk.items()}
            if lane.name.startswith("lin_") else {"x": copies[f"x{ins[0]}_c{pk[ins[0]]}"]}
            for lane, ins, pk in zip(mach.mfm, reads, picks)]


#: A rule's Z among the registered names of a cut (``z<o>_<rule>``, ``L<lane>_z<o>_<rule>``).
_Z_NAME = re.compile(r"(?:^|_)z\d+_\d+$")


def _cutter(m, top):
    """The register cuts of ``top`` (its ``stages``, its ``reset``) as ``cut(name, data)``."""
    def cut(name, data, keep=False, kept=None):
        if keep or kept is None:
            return register_cut(m, name, name in top.stages, data, keep=keep, reset=top.reset)
        # the values ``kept`` selects keep their registers (kept), the others do not
        out = register_cut(m, name, name in top.stages,
                           {k: v for k, v in data.items() if not kept(k)}, reset=top.reset)
        out.update(register_cut(m, name, name in top.stages,
                                {k: v for k, v in data.items() if kept(k)}, keep=True,
                                reset=top.reset))
        return {k: out[k] for k in data}
    return cut


def finish_fine(m, top, mach, ovals, carry, cut) -> None:
    """From the OM cut on: ``wm_in`` (O and Z once more, kept, in front of the multipliers),
    the products and trees, the tail. ``ovals`` per oid its O (None: the constant o_max),
    ``carry`` ``valid`` and the Z signals."""

    view = top.view
    zs = {k: v for k, v in carry.items() if k != "valid"}
    dsp = None
    wms = wm_cuts(view, mach)
    if len(wms) > 2 and set(wms) <= set(top.stages):
        # registered multipliers (hdl_gen.dsp): their own registers take O and Z before
        # wm_in; the fabric registers hold what the shift-add terms and the DEN read
        dsp = (dict(ovals), dict(zs))
        fabric = {pr.zname for pr in mach.products if pr.kind == "o"}
        zs = {k: v for k, v in zs.items() if k in fabric}
    # registered multipliers: no keep on the fabric registers' wires (a register Yosys would
    # merge with them could not be packed), the cut's name keeps their cells apart
    # (hdl_gen.pipeline.KEEP_CUTS)
    data = cut("wm_in", {"valid": carry["valid"],
                         **{f"o_{r}": v for r, v in ovals.items() if v is not None},
                         **zs}, keep=dsp is None)
    ovals = {r: None if v is None else data[f"o_{r}"] for r, v in ovals.items()}
    data, den_of = _build_sums(m, mach, ovals, data, cut, dsp)
    if view.defuzz == "wtsum":
        _wtsum_tail(m, top, data, den_of, cut)
        return
    _defuzz_tail(m, top, data, den_of)


def _wm_terms(m, mach, ovals, zs, dsp=None) -> tuple:
    """``({tree: (values, terms)}, late)``: the WM terms of every NUM tree (``n<o>``) and,
    wtaver, every DEN tree (``d<k>``); ``ovals[oid]`` None for a constant O. ``dsp``: None,
    or the O and Z values in front of ``wm_in`` that registered multipliers
    (:class:`hdl_gen.dsp.RegisteredMultiplier`) take; ``late`` then names the terms they
    give (``"<tree>__<index>"``), already registered by them at ``wm``."""
    from .dsp import RegisteredMultiplier

    trees = {}
    late = set()
    for o, terms in _num_terms(mach).items():
        values = []
        for k, (src, tm) in enumerate(terms):
            sig = Signal(signed(tm.width), name=f"a{o}_{k}")
            if src[0] == "pp" and dsp is not None:
                _, pr, ta, tb, shift = src
                a, b = _slice(dsp[0][pr.oid], *ta), _slice(dsp[1][pr.zname], *tb)
                unit = m.submodules[f"mul{o}_{k}"] = RegisteredMultiplier(
                    a_shape=a.shape(), b_shape=b.shape(), target=mach.view.dsp)
                m.d.comb += [unit.a.eq(a), unit.b.eq(b)]
                # a tile product O[tile]·Z[tile] (one hard multiplier, its registers)
                m.d.comb += sig.eq(unit.p << shift)
                late.add(f"n{o}__{k}")
            elif src[0] == "pp":
                _, pr, ta, tb, shift = src
                # a tile product O[tile]·Z[tile] (one hard multiplier)
                m.d.comb += sig.eq((_slice(ovals[pr.oid], *ta) * _slice(zs[pr.zname], *tb))
                                   << shift)
            elif src[0] == "oz":
                m.d.comb += sig.eq(as_signed(ovals[src[1].oid]) << src[2])
            elif src[0] == "zo":
                m.d.comb += sig.eq(zs[src[1].zname] << src[2])
            else:
                m.d.comb += sig.eq(Const(src[1]))
            values.append(sig)
        trees[f"n{o}"] = (values, [tm for _, tm in terms])
    if mach.view.defuzz == "wtaver":
        for dk, key in enumerate(mach.dens):
            values = [Const(mach.o_max[r], unsigned(mach.o_max[r].bit_length()))
                      if ovals[r] is None else ovals[r] for r in key]
            trees[f"d{dk}"] = (values, [_Term(0, mach.o_max[r]) for r in key])
    return trees, late


def _held_cut(cut, name, valid, trees, late) -> dict:
    """The cut ``name`` of ``valid`` and the tree terms, those named in ``late`` passed on
    unregistered (a registered multiplier's output, registered inside it)."""
    listed = _listed({"valid": valid}, trees)
    held = {k: listed.pop(k) for k in late}
    data = cut(name, listed)
    data.update(held)
    return data


def _build_sums(m, mach, ovals, data, cut, dsp=None) -> tuple:
    """WM and the adder trees, level by level (cuts ``wm``, ``t1`` .., ``sum``); wtsum: "some
    rule fired" in the first level. ``dsp``: the O and Z values of registered multipliers
    (:func:`_wm_terms`), whose register levels between ``wm_in`` and ``wm`` are the cuts of
    :func:`wm_cuts`. Returns the ``sum`` cut's data and the DEN name of every output (None: no
    rule drives it)."""

    view = mach.view
    zs = {k: v for k, v in data.items() if k[0] == "z"}
    trees, late = _wm_terms(m, mach, ovals, zs, dsp)
    fired = {}
    if view.defuzz == "wtsum":
        for dk, key in enumerate(mach.dens):
            var = [ovals[r] for r in key if ovals[r] is not None]
            fired[dk] = len(var) < len(key)          # a rule without antecedent: always
            trees[f"f{dk}"] = (var, None)
    for name in wm_cuts(view, mach)[1:] if dsp is not None else ("wm",):
        data = _held_cut(cut, name, data["valid"], trees, late)
        trees = _unlisted(data, trees)
    if mach.wm_o:
        data = cut("wm_o", _listed({"valid": data["valid"]}, trees))
        trees = _unlisted(data, trees)
    depth = _tree_depth(mach)
    for lv in range(1, depth + 1):
        for name, (values, ts) in list(trees.items()):
            if ts is None:
                # "some rule fired": an OR of every O
                sig = Signal(name=f"fired{name[1:]}")
                m.d.comb += sig.eq(Const(1) if fired[int(name[1:])] else Cat(*values).any())
                trees[name] = ([sig], [_Term(0, 1)])
            elif len(values) > 1:
                trees[name] = _tree_level(m, values, ts, f"{name}_l{lv}")
        if lv < depth:
            data = cut(f"t{lv}", _listed({"valid": data["valid"]}, trees))
            trees = _unlisted(data, trees)
            continue
        out = {"valid": data["valid"]}
        for o, outp in enumerate(view.outputs):
            if outp.consequents:
                _, (nlo, nhi), _ = _out_ranges(view, o)
                num = Signal(signed(bits_for_range(nlo, nhi, signed=True)), name=f"num{o}")
                m.d.comb += num.eq(trees[f"n{o}"][0][0])
                out[f"num{o}"] = num
        for dk, key in enumerate(mach.dens):
            if view.defuzz == "wtaver":
                hi = max(1, sum(mach.o_max[r] for r in key))
                den = Signal(unsigned(bits_for_range(0, hi, signed=False)), name=f"den{dk}")
                m.d.comb += den.eq(trees[f"d{dk}"][0][0])
                out[f"den{dk}"] = den
            else:
                out[f"fired{dk}"] = trees[f"f{dk}"][0][0]
        data = cut("sum", out)
    word = "den" if view.defuzz == "wtaver" else "fired"
    return data, [None if dk is None else f"{word}{dk}" for dk in mach.den_of]


def _listed(data, trees) -> dict:
    for name, (values, _) in trees.items():
        data.update({f"{name}__{j}": v for j, v in enumerate(values)})
    return data


def _unlisted(data, trees) -> dict:
    return {name: ([data[f"{name}__{j}"] for j in range(len(values))], ts)
            for name, (values, ts) in trees.items()}


def _input(lane) -> int:
    return int(lane.name[2:].split("_")[0])


def _run(m, lanes, states, names, cut, carry, params=None, kept=None) -> tuple:
    """Run ``lanes`` from ``states`` (one dict per lane) through the cuts ``names``: step j of
    every lane, then cut j. Every value of ``carry`` (``valid`` among them) travels beside them;
    list values of a state (a tree level) are registered one by one, keys ending in ``_t``
    (their bounds) are not registered. A cut after a step ``(("route",),)`` keeps its
    registers. ``params`` (a retunable core's :class:`hdl_gen.tunable.Params`) reads, in
    every step, the bank of the sample's bit ``carry["bank"]``. ``kept`` (None, or a predicate
    on the registered names) keeps those registers in every cut. Returns ``(states, carry)``
    after the last cut."""
    states = [dict(s) for s in states]
    for j, cname in enumerate(names):
        if params is not None:
            params.bit = carry["bank"]
        for lane, state in zip(lanes, states):
            if j < len(lane.steps):
                new = dict(lane.steps[j][1](m, state))
                state.clear()
                state.update(new)
        data = dict(carry)
        for q, state in enumerate(states):
            for k, v in state.items():
                if k.endswith("_t"):
                    continue
                if isinstance(v, list):
                    data.update({f"L{q}_{k}__{i}": x for i, x in enumerate(v)})
                else:
                    data[f"L{q}_{k}"] = v
        keep = any(j < len(lane.steps) and lane.steps[j][0] in ((("route",),), (("fan",),))
                   for lane in lanes)
        data = cut(cname, data, keep=keep, kept=kept)
        carry = {k: data[k] for k in carry}
        for q, state in enumerate(states):
            for k in list(state):
                if k.endswith("_t"):
                    continue
                if isinstance(state[k], list):
                    state[k] = [data[f"L{q}_{k}__{i}"] for i in range(len(state[k]))]
                else:
                    state[k] = data[f"L{q}_{k}"]
    return states, carry


def _wtsum_tail(m, top, data, den_of, cut):
    """wtsum with the fine structure: ``v = (NUM + 2^(s−1) − D·2^s) >> s`` (one adder, cut
    ``round``; equal to rhu(NUM, s) − D), then the saturation, MID and the output register."""
    view = top.view
    n, So = view.n, view.so
    lo, hi = -(1 << n), (1 << n) - 1
    vals = {"valid": data["valid"]}
    for o, out in enumerate(view.outputs):
        if not out.consequents:
            continue
        s = So + out.zf - n
        num = data[f"num{o}"]
        if s > 0:
            expr = (num + Const((1 << (s - 1)) - (out.d << s))) >> s
        elif s == 0:
            expr = num - Const(out.d)
        else:
            expr = (num << -s) - Const(out.d)
        v = Signal(signed(len(expr) + 1), name=f"sum{o}")
        # rhu(NUM, So + zf − N) − D in one adder
        m.d.comb += v.eq(expr)
        vals[f"v{o}"] = v
        vals[den_of[o]] = data[den_of[o]]
    data = cut("round", vals)
    vds = []
    for o, out in enumerate(view.outputs):
        if not out.consequents:
            vds.append(Const(out.mid, signed(n + 1)))
            continue
        v = data[f"v{o}"]
        vd = Signal(signed(n + 1), name=f"vd{o}")
        # sat to [−2^N, 2^N − 1]; MID when no rule fired
        m.d.comb += vd.eq(Mux(~data[den_of[o]], out.mid, Mux(v < lo, lo, Mux(v > hi, hi, v))))
        vds.append(vd)
    valid = data["valid"]
    res = cut("out", {"valid": valid,
                      **{p: Mux(valid, v, 0) for p, v in zip(top.output_ports, vds)}})
    m.d.comb += top.out_valid.eq(res["valid"])
    m.d.comb += [getattr(top, p).eq(res[p]) for p in top.output_ports]


# -- the output stage ------------------------------------------------------------------------

def _defuzz_tail(m, top, data, den_of) -> None:
    """The outputs of a ``wtaver`` general TS-FIM ``top`` (its view, stages and ports) from the
    ``sum`` cut's ``data`` (``valid``, ``num{o}`` and the DEN signals named by ``den_of[o]``):
    per output the quotient (:class:`hdl_gen.quotient.QuotientPath`, ``top.divider`` fixed or
    binary32), MID where DEN = 0 or no rule drives the output, the ``out`` cut, every vd 0 on
    invalid slots."""
    view = top.view
    divider = top.divider
    coarse = general_cuts(view, divider)
    qcuts = set(coarse[coarse.index("sum") + 1:-1])
    qstages = tuple(s for s in top.stages if s in qcuts)
    size = _quotient_size(view, divider) if _driven(view) else {}
    vds = []
    valid = data["valid"]
    for o, out in enumerate(view.outputs):
        if not out.consequents:
            vds.append(Const(out.mid, signed(view.n + 1)))
            continue
        unit = m.submodules[f"quotient{o}"] = _OutputQuotient(
            plan=_quotient_plan(view, o), divider=divider, stages=qstages, size=size,
            zero=out.mid, reset=top.reset, target=view.dsp)
        m.d.comb += [unit.in_valid.eq(data["valid"]), unit.num.eq(data[f"num{o}"]),
                     unit.den.eq(data[den_of[o]])]
        vds.append(unit.vd)
        if o == _driven(view)[0]:
            valid = unit.out_valid
    # output register: every vd = 0 on invalid slots
    res = register_cut(m, "out", "out" in top.stages,
                       {"valid": valid,
                        **{p: Mux(valid, v, 0) for p, v in zip(top.output_ports, vds)}})
    m.d.comb += top.out_valid.eq(res["valid"])
    m.d.comb += [getattr(top, p).eq(res[p]) for p in top.output_ports]


class _OutputQuotient(wiring.Component):
    """One output's quotient, ``VD = sat(rhu(NUM·2^N / (DEN·2^zf)))`` (fixed) or
    ``F2FP(FDiv(FP2F(NUM), FP2F(DEN)))`` (binary32), ``zero`` (MID) when DEN = 0
    (:class:`hdl_gen.quotient.QuotientPath`; ``size`` its ``steps`` or ``levels``)."""

    def __init__(self, *, plan, divider, stages, size, zero, reset, target=None):
        self._path = QuotientPath(plan=plan, divider=divider, stages=stages, reset=reset,
                                  target=target if divider == "fixed" else None, **size)
        self._zero = zero
        super().__init__({"in_valid": In(1), "num": In(plan.num.shape()),
                          "den": In(plan.den.shape()), "out_valid": Out(1),
                          "vd": Out(plan.vd.shape())})

    @property
    def latency(self) -> int:
        return self._path.latency

    def elaborate(self, platform):
        m = Module()
        valid, vd = self._path.build(m, self.in_valid, self.num, self.den, zero=self._zero)
        m.d.comb += [self.vd.eq(vd), self.out_valid.eq(valid)]
        return m
