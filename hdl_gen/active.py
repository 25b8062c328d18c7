"""The active-rule TS-FIMM: only the (at most) 4 rules that can fire are computed.

Where at every input value at most two membership functions of each input are non-zero (the
precondition of :mod:`golden.active`, checked exactly from the breakpoints when the design is
built), at most 2 × 2 rules have a non-zero strength, and the other rules add exactly 0 to both
exact integer sums of ``docs/numerics.md`` §OFM. This machine computes those four and gives, bit
for bit, the VD of :class:`hdl_gen.tsfimm.TSFIMM`:

======  ===========================================================================
cut     what is registered
======  ===========================================================================
in      the inputs x0, x1
seg     the segment of each input (x compared with the sorted breakpoints), x0, x1 and the
        consequents' shift-add products Aq·x0 + Bq·x1
mfm_d   the ramp differences δ of the four slots and the consequents of the four rules
mfm_r   the rounded slope products of the four slots
mfm     the two active degrees of each input and the consequents
om      the four rule strengths (and the consequents)
wm_pp   the partial products of the four products (Z split in 17-bit tiles), when enabled
wm      the four products (and the strengths)
wm_p    the products once more (the DSP48E1's MREG and PREG)
t1      the first level of the numerator and denominator trees
sum     the numerator A and the denominator B
...     the cuts of the divider path, :func:`hdl_gen.quotient.quotient_cuts` (binary32:
        fp2f_a, fp2f_l<k>, fp2f_g, fp2f, d1..d26, div, f2fp_s; fixed: fp2f, d1..dK-1, div)
out     the output vd
======  ===========================================================================

:func:`active_cuts` gives the list for a plan and a divider. ``arch="oneshot"`` is ``("out",)``
(latency 1) and ``arch="pipeline"`` is ``("in", "mfm", "om", "out")`` (latency 4), the same
latencies as the TS-FIMM; :func:`place_active` places the cuts for ``--fmax`` on a target.
"""

from __future__ import annotations

import dataclasses

from amaranth.hdl import Cat, Const, Module, Mux, Signal, Value, signed, unsigned
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from golden.active import InputSegments, check_active, segments
from golden.formats import Q, bits_for_range
from golden.plan import TSFIMPlan

from .constmul import adder_count, const_mul
from .membership import ramp_degree
from .ofm import TILE_BITS, wm_bounds
from .mux import select
from .pipeline import check_stages, data_register, register_cut
from .quotient import DIVIDERS, QuotientPath, quotient_cuts
from .variants import TSFIMM_PRESETS, delay_to, latency

__all__ = ["RULES", "make_tsfimm", "CUTS", "ARCH_STAGES", "PROBES", "SHIFT_ADD_LIMIT",
           "active_cuts", "quotient_plan", "active_segment_delays", "place_active",
           "shift_add_adders", "consequent_mode", "SegmentFinder",
           "ActiveDegrees", "ActiveConsequents", "ActiveTSFIMM"]

#: The rule sets of a TS-FIMM: every rule (the paper's machine) or the active ones.
RULES = ("all", "active")

#: The coarse register cut points of the active-rule TS-FIMM (every plan and divider).
CUTS = ("in", "seg", "mfm", "om", "wm", "sum", "fp2f", "div", "out")

#: The two variants and their cut points (latencies as the TS-FIMM's).
ARCH_STAGES = TSFIMM_PRESETS

#: Probe signals and the cut that closes the segment computing each (None: the output;
#: the quotient's own probes are placed by :class:`hdl_gen.quotient.QuotientPath`).
PROBES = {"seg0": "seg", "seg1": "seg", "mu0": "mfm", "mu1": "mfm", "z": "mfm", "o": "om",
          "a": "wm", "den": "sum", "num": "sum", "a_f32": None, "b_f32": None,
          "den_zero": None, "q_f32": None, "vd": None}

#: Terms of the two adder trees (the four rules).
_TERMS = 4

#: The consequents are shift-add (muxed between the distinct (Aq, Bq) pairs) when that costs at
#: most this many adders; beyond, Aq and Bq are selected per rule and multiplied at run time.
SHIFT_ADD_LIMIT = 24


def _check_plan(plan):
    if not isinstance(plan, TSFIMPlan):
        raise TypeError(f"plan must be a golden.plan.TSFIMPlan (make_plan(spec).tsfim), "
                        f"not {plan!r}")
    return plan


def _wm_range(plan):
    """Integer range of every product O_r·Z_r (the widest rule's)."""
    bounds = wm_bounds(plan)
    return min(b[0] for b in bounds), max(b[1] for b in bounds)


def quotient_plan(plan: TSFIMPlan) -> TSFIMPlan:
    """``plan`` with the formats of the 4-term sums as ``num`` and ``den`` (what the quotient of
    the active-rule machine divides; narrower than the F0·F1-term ones)."""
    _check_plan(plan)
    lo, hi = _wm_range(plan)
    num = Q.for_range(_TERMS * lo, _TERMS * hi, plan.num.frac_bits, signed=True)
    den = Q.for_range(0, _TERMS << plan.o.frac_bits, plan.den.frac_bits, signed=False)
    return dataclasses.replace(plan, num=num, den=den)


def active_cuts(plan, divider="binary32") -> tuple:
    """Every register cut point of the active-rule TS-FIMM of ``plan`` with ``divider``."""
    if divider not in DIVIDERS:
        raise ValueError(f"divider must be one of {', '.join(DIVIDERS)}, not {divider!r}")
    return (("in", "seg", "mfm_d", "mfm_r", "mfm", "om", "wm_pp", "wm", "wm_p", "t1", "sum")
            + quotient_cuts(quotient_plan(plan), divider) + ("out",))


def active_segment_delays(plan, divider, target, *, controller=None):
    """The active-rule TS-FIMM's statement for :func:`hdl_gen.timing.place`
    (:class:`hdl_gen.timing.Segments`: the estimated delay of the logic closed by each cut, an
    ESTIMATE on the delay model of :mod:`hdl_gen.timing`); ``controller`` adds the Fuzzy-PI's
    IPM."""
    from .ipm import with_ipm
    from .quotient import quotient_segments
    from .timing import Segments, model
    from .tsfimm import ALWAYS

    d = model(target)
    n = plan.n
    segs = segments(plan)
    ramps = [r for i in (0, 1) for mf in plan.mfs(i) for r in mf.ramps]
    wd = max(r.delta.width for r in ramps)
    wp = max(r.product.width for r in ramps)
    kadd = max(adder_count(r.k) for r in ramps)
    wz = max(r.z.width for r in plan.rules) + plan.z_shift
    count = max(s.count for s in segs)
    sel = max(1, (count - 1).bit_length())
    seg = {"in": 0.0}
    # comparators with the bounds, then the priority chain; beside them the consequents'
    # shift-add products (registered at "seg" when it is enabled)
    lin = (max(1, shift_add_adders(plan)).bit_length() if consequent_mode(plan) == "shift-add"
           else 0) * d.add(wz)
    seg["seg"] = max(d.add(plan.f + 2) + d.lut(sel), lin)
    # the tables by segment and δ; beside them the rule tables and the consequent sums
    mul = d.mul_ns if consequent_mode(plan) == "multiply" else 0.0
    seg["mfm_d"] = max(d.lut(sel) + d.add(wd), d.lut(3) + mul + d.add(wz))
    # the slope products and their rounding
    seg["mfm_r"] = (kadd + 1) * d.add(wp)
    # the saturation and the slot multiplexer
    seg["mfm"] = d.add(n + 2) + d.lut(1 + sel)
    seg["om"] = d.add(n + 1) + d.lut()
    zw = max(r.z.width for r in plan.rules)
    lo, hi = _wm_range(plan)
    wm_w = bits_for_range(lo, hi, signed=True)
    if n + 2 <= d.mul_b and zw <= d.mul_a:
        seg["wm_pp"] = None
        seg["wm"] = d.mul_ns
    else:
        seg["wm_pp"] = d.mul_ns
        seg["wm"] = d.add(wm_w)
    seg["wm_p"] = 0.0
    seg["t1"] = d.add(wm_w + 1)
    seg["sum"] = d.add(wm_w + 2)
    qplan = quotient_plan(plan)
    tail = quotient_segments(qplan, divider, d)
    order = list(active_cuts(plan, divider))
    for c in order[order.index("sum") + 1:]:
        seg[c] = tail[c]
    cuts = tuple((c, seg[c]) for c in order if seg.get(c, 0.0) is not None)
    # the active datapath has the cut names of the TS-FIMM around the products
    stated = Segments(cuts=cuts, always=ALWAYS[target],
                      ensure=((("wm_pp", "wm_p", "t1"), "wm_p"),))
    return stated if controller is None else with_ipm(stated, controller, d)


def place_active(plan, *, divider="binary32", target, fmax_mhz, controller=None):
    """:func:`hdl_gen.timing.place` for the active-rule TS-FIMM (its own segment delays)."""
    from .timing import place

    return place(active_segment_delays(plan, divider, target, controller=controller),
                 target=target, fmax_mhz=fmax_mhz)


def _rom(m, index, values, shape, name):
    """A constant table ``values[index]`` (combinational, a multiplexer tree)."""
    out = Signal(shape, name=name)
    m.d.comb += out.eq(select(index, values))
    return out


def _signed_shape(values):
    return signed(bits_for_range(min(values + [0]), max(values + [0]), signed=True))


def shift_add_adders(plan: TSFIMPlan) -> int:
    """Adders of the shift-add products ``Aq·X0 + Bq·X1`` of the distinct (Aq, Bq) pairs."""
    rules = plan.rules
    count = sum(adder_count(a) for a in {r.aq for r in rules})
    count += sum(adder_count(b) for b in {r.bq for r in rules})
    return count + sum(1 for a, b in {(r.aq, r.bq) for r in rules} if a and b)


def consequent_mode(plan: TSFIMPlan) -> str:
    """``"shift-add"`` while :func:`shift_add_adders` <= :data:`SHIFT_ADD_LIMIT`, else
    ``"multiply"`` (Aq, Bq selected per rule and multiplied at run time)."""
    return "shift-add" if shift_add_adders(_check_plan(plan)) <= SHIFT_ADD_LIMIT else "multiply"


class SegmentFinder(wiring.Component):
    """Segment of an input: ``seg = #{p in bounds : X·2^(F−N) >= p·2^(F−T)}``.

    The bounds are the breakpoints strictly inside (−1, 1) of one input, sorted
    (:class:`golden.active.InputSegments`); segment s is ``[bounds[s−1], bounds[s])``.

    Parameters
    ----------
    segments : golden.active.InputSegments
    n : int
        Resolution N.

    Attributes
    ----------
    x : In(signed(N + 1))
    seg : Out(range(segments.count))

    Notes
    -----
    Latency 0. Cost: ``len(bounds)`` comparators with constants, a priority chain; no multiplier.
    """

    def __init__(self, *, segments, n):
        if not isinstance(segments, InputSegments):
            raise TypeError(f"segments must be a golden.active.InputSegments, not {segments!r}")
        self._segments = segments
        self._n = n
        super().__init__({"x": In(signed(n + 1)), "seg": Out(range(segments.count))})

    @property
    def latency(self) -> int:
        """Combinational: 0."""
        return 0

    def elaborate(self, platform):
        m = Module()
        seg = self._segments
        f = max(self._n, seg.t)
        x_f = self.x << (f - self._n)
        value = Const(0, self.seg.shape())
        for s, p in enumerate(seg.bounds):
            # from the lowest bound up: x >= p_s puts x in segment s + 1 or beyond
            value = Mux(x_f >= Const(p << (f - seg.t)), s + 1, value)
        m.d.comb += self.seg.eq(value)
        return m


def _hardware_slots(seg: InputSegments, mfs) -> tuple:
    """Per segment ``(slot0, slot1)``: falling ramps in slot 0 and rising ones in slot 1 where
    possible (so each slot's ramps share their direction), None for no MF."""
    out = []
    for slots in seg.slots:
        if len(slots) > 2:
            raise ValueError("more than two active membership functions in a segment")
        direction = lambda sl: mfs[sl.mf].ramps[sl.ramp].direction
        slots = list(slots)
        if len(slots) == 2:
            if direction(slots[0]) == "rise" and direction(slots[1]) == "fall":
                slots.reverse()
        elif len(slots) == 1:
            slots = [None, slots[0]] if direction(slots[0]) == "rise" else [slots[0], None]
        else:
            slots = [None, None]
        out.append(tuple(slots))
    return tuple(out)


class ActiveDegrees(wiring.Component):
    """The two active membership degrees of one input in its segment (paper §4.2.1).

    For slot j in {0, 1} and segment s, the active MF ``mf[j]`` of s is on one ramp (μRT, μLT,
    the rise or the fall of μT) and ::

        δ  = HI·2^(F−T) − X·2^(F−N)   (fall)   or   X·2^(F−N) − LO·2^(F−T)   (rise)
        mu[j] = sat(rhu(δ·k, g), 0, 2^N)                  (docs/numerics.md §MFM)

    with the constants of that ramp. The ramps of a slot with the same (k, g) share one
    multiply-round-saturate: their constants HI or LO are selected by the segment first. A slot
    with no MF in a segment gives 0.

    Parameters
    ----------
    plan : golden.plan.TSFIMPlan
    input_index : int
        0 or 1.

    Attributes
    ----------
    x : In(signed(N + 1))
    seg : In(range(segments))
    mu : Out(unsigned(N + 1)).array(2)
        The degrees of the two slots.
    mf : Out(range(F_i)).array(2)
        The MF index of each slot (0 where the slot is empty; its degree is 0 there).

    cuts : tuple of str
        Registers inside, an ordered subset of ``("delta", "round")``: after δ (and the
        segment), after the rounded products (latency ``len(cuts)``; ``mf`` is combinational
        from ``seg``).

    Notes
    -----
    Latency ``len(cuts)``. Cost: no multiplier; per slot one subtractor, the shift-add of k
    (wiring for a power of two) and a rounding adder and saturation per distinct (k, g) of its
    ramps (one for the paper's controller), constant tables indexed by the segment.
    """

    def __init__(self, *, plan, input_index, cuts=()):
        self._plan = _check_plan(plan)
        if input_index not in (0, 1):
            raise ValueError(f"input_index must be 0 or 1, not {input_index!r}")
        self._cuts = check_stages(cuts, ("delta", "round"), what="cuts")
        self._i = input_index
        self._seg = segments(plan)[input_index]
        self._mfs = plan.mfs(input_index)
        self._slots = _hardware_slots(self._seg, self._mfs)
        super().__init__({"x": In(signed(plan.n + 1)), "seg": In(range(self._seg.count)),
                          "mu": Out(unsigned(plan.mu.width)).array(2),
                          "mf": Out(range(len(self._mfs))).array(2)})

    @property
    def latency(self) -> int:
        """Clock cycles from ``x``/``seg`` to ``mu``: ``len(cuts)``."""
        return len(self._cuts)

    def _groups(self, j):
        groups = {}
        for s, slots in enumerate(self._slots):
            sl = slots[j]
            if sl is not None:
                rp = self._mfs[sl.mf].ramps[sl.ramp]
                groups.setdefault((rp.k, rp.g), []).append((s, rp))
        return groups

    @property
    def ramps(self) -> int:
        """Multiply-round-saturate units (one per slot and distinct (k, g))."""
        return sum(len(self._groups(j)) for j in (0, 1))

    def elaborate(self, platform):
        m = Module()
        plan = self._plan
        n, t, f = plan.n, plan.t, plan.f
        x_f = self.x << (f - n)
        count = self._seg.count
        seg_late = self.seg
        for c in self._cuts:
            # the segment travels with the ramps to the slot multiplexer
            reg = data_register(seg_late.shape(), name=f"seg_{c}_r")
            m.d.sync += reg.eq(seg_late)
            seg_late = reg
        for j in (0, 1):
            tag = f"s{j}"
            group_mu = {}
            for gi, ((k, g), members) in enumerate(sorted(self._groups(j).items())):
                name = f"{tag}_r{gi}"
                by_seg = dict(members)
                first = members[0][1]
                rps = [by_seg.get(s, first) for s in range(count)]
                rise = [rp.direction == "rise" for rp in rps]
                consts = [(rp.lo if rp.direction == "rise" else rp.hi) << (f - t) for rp in rps]
                c = _rom(m, self.seg, consts, _signed_shape(consts), f"{name}_const")
                delta = Signal(signed(max(rp.delta.width for _, rp in members)),
                               name=f"{name}_delta")
                if all(rise):
                    # δ = X·2^(F−N) − LO·2^(F−T)
                    m.d.comb += delta.eq(x_f - c)
                elif not any(rise):
                    # δ = HI·2^(F−T) − X·2^(F−N)
                    m.d.comb += delta.eq(c - x_f)
                else:
                    up = _rom(m, self.seg, [int(r) for r in rise], 1, f"{name}_rise")
                    m.d.comb += delta.eq(Mux(up, x_f - c, c - x_f))
                if "delta" in self._cuts:
                    reg = data_register(delta.shape(), name=f"{name}_delta_r")
                    m.d.sync += reg.eq(delta)
                    delta = reg
                width = max(rp.product.width for _, rp in members)
                mu = ramp_degree(m, delta, k=k, g=g, product_width=width, mu=plan.mu,
                                 name=name,
                                 cuts=tuple(c for c in self._cuts if c == "round"))
                for s, _ in members:
                    group_mu[s] = mu
            # the slot's degree: the ramp of its segment, 0 where it holds no MF
            distinct = {id(v) for v in group_mu.values()}
            if len(group_mu) == count and len(distinct) == 1:
                m.d.comb += self.mu[j].eq(next(iter(group_mu.values())))
            else:
                m.d.comb += self.mu[j].eq(select(seg_late,
                                                  [group_mu.get(s, 0) for s in range(count)]))
            index = [0 if sl[j] is None else sl[j].mf for sl in self._slots]
            m.d.comb += self.mf[j].eq(_rom(m, self.seg, index, range(len(self._mfs)),
                                           f"{tag}_mf"))
        return m


class ActiveConsequents(wiring.Component):
    """Consequents of the four active rules (paper eq. (7), §4.2.3).

    Rule slot r = 2·i + j pairs slot i of x0 (MF ``l[i]``) with slot j of x1 (MF ``k[j]``), rule
    g = l·F1 + k::

        Z_r = rhu(Aq_g·X0 + Bq_g·X1 + Cq_g·2^N, z_shift)

    ``mode="shift-add"``: the products ``Aq·X0 + Bq·X1`` of each distinct (Aq, Bq) pair are formed
    once as shift-add (:func:`hdl_gen.constmul.const_mul`) and selected per rule; ``Cq_g·2^N`` plus
    the rounding half is a constant table indexed by (l, k). ``mode="multiply"``: Aq_g and Bq_g
    are selected by (l, k) and multiplied at run time. :attr:`mode` is the cheaper one: shift-add
    while it costs at most :data:`SHIFT_ADD_LIMIT` adders.

    Parameters
    ----------
    plan : golden.plan.TSFIMPlan
    lead : bool
        Register the products ``Aq·X0 + Bq·X1`` (and x0, x1) inside: x0, x1 then lead l, k by
        one clock (the products are formed beside the segment finders). Default False.

    Attributes
    ----------
    x0, x1 : In(signed(N + 1))
    l : In(range(F0)).array(2)
    k : In(range(F1)).array(2)
    z : Out(signed(Wz)).array(4)
        ``Wz = max_g rules[g].z.width``, combinational from l, k.

    Notes
    -----
    Latency 0. Cost: shift-add: :attr:`adders` adders for the pairs, 4 adders with the constant
    tables, 4 pair multiplexers (none for one pair, as in the paper's controller); multiply: 8
    multipliers of (N+1) × (N+1) bits and 8 adders.
    """

    def __init__(self, *, plan, lead=False):
        self._plan = _check_plan(plan)
        self._lead = bool(lead)
        self._pairs = sorted({(r.aq, r.bq) for r in plan.rules})
        self._zw = max(r.z.width for r in plan.rules)
        self._mode = consequent_mode(plan)
        v = plan.x.width
        super().__init__({"x0": In(signed(v)), "x1": In(signed(v)),
                          "l": In(range(plan.f0)).array(2), "k": In(range(plan.f1)).array(2),
                          "z": Out(signed(self._zw)).array(4)})

    @property
    def shift_add_adders(self) -> int:
        """Adders of the shift-add products of the distinct (Aq, Bq) pairs."""
        return shift_add_adders(self._plan)

    @property
    def mode(self) -> str:
        """``"shift-add"`` or ``"multiply"``."""
        return self._mode

    @property
    def multipliers(self) -> int:
        """Run-time multipliers: 0 (shift-add) or 8 (multiply)."""
        return 0 if self._mode == "shift-add" else 8

    @property
    def latency(self) -> int:
        """Clock cycles by which x0, x1 lead l, k: 1 with ``lead``, else 0 (z follows l, k
        combinationally)."""
        return int(self._lead)

    def _table(self, m, l, k, values, shape, name):
        """``values[l·F1 + k]`` as a constant table indexed by (l, k)."""
        plan = self._plan
        kb = len(Value.cast(k))
        table = [values[0]] * (plan.f0 << kb)
        for g, v in enumerate(values):
            table[(g // plan.f1) << kb | (g % plan.f1)] = v
        return _rom(m, Cat(k, l), table, shape, name)

    def elaborate(self, platform):
        m = Module()
        plan = self._plan
        x = plan.x
        n, zs = plan.n, plan.z_shift
        half = (1 << (zs - 1)) if zs else 0
        cz = [(r.cq << n) + half for r in plan.rules]
        lins = []
        if self._mode == "shift-add":
            products = {}
            for i, xi in ((0, self.x0), (1, self.x1)):
                for c in sorted({r.aq if i == 0 else r.bq for r in plan.rules} - {0}):
                    lo, hi = sorted((c * x.min_int, c * x.max_int))
                    tag = f"m{-c}" if c < 0 else str(c)
                    sig = Signal(_signed_shape([lo, hi]), name=f"x{i}_times_{tag}")
                    # Aq·X0 (or Bq·X1) as shift-add
                    m.d.comb += sig.eq(const_mul(xi, c))
                    products[i, c] = (sig, lo, hi)
            bounds = []
            for a, b in self._pairs:
                terms = [products[i, c] for i, c in ((0, a), (1, b)) if c]
                lo = sum(tm[1] for tm in terms)
                hi = sum(tm[2] for tm in terms)
                sig = Signal(_signed_shape([lo, hi]), name=f"lin_{len(lins)}")
                # Aq·X0 + Bq·X1
                m.d.comb += sig.eq(sum((tm[0] for tm in terms), Const(0, signed(1))))
                if self._lead:
                    reg = data_register(sig.shape(), name=f"lin_{len(lins)}_r")
                    m.d.sync += reg.eq(sig)
                    sig = reg
                lins.append(sig)
                bounds += [lo, hi]
            lin_shape = _signed_shape(bounds)
        x0, x1 = self.x0, self.x1
        if self._lead and self._mode == "multiply":
            x0 = data_register(self.x0.shape(), name="x0_r")
            x1 = data_register(self.x1.shape(), name="x1_r")
            m.d.sync += [x0.eq(self.x0), x1.eq(self.x1)]
        pair_of = [self._pairs.index((r.aq, r.bq)) for r in plan.rules]
        for r in range(4):
            i, j = divmod(r, 2)
            l, k = self.l[i], self.k[j]
            c = self._table(m, l, k, cz, _signed_shape(cz), f"z{r}_const")
            if self._mode == "shift-add":
                if len(lins) == 1:
                    lin = lins[0]
                else:
                    sel = self._table(m, l, k, pair_of, range(len(lins)), f"z{r}_pair")
                    lin = Signal(lin_shape, name=f"z{r}_lin")
                    m.d.comb += lin.eq(select(sel, lins))
                full = lin + c
            else:
                aq = [rr.aq for rr in plan.rules]
                bq = [rr.bq for rr in plan.rules]
                a = self._table(m, l, k, aq, _signed_shape(aq), f"z{r}_a")
                b = self._table(m, l, k, bq, _signed_shape(bq), f"z{r}_b")
                # Aq·X0 + Bq·X1 with the coefficients of the rule, run-time multipliers
                full = a * x0 + b * x1 + c
            zfull = Signal(signed(len(full)), name=f"z{r}_full")
            # Z = rhu(Aq·X0 + Bq·X1 + Cq·2^N, z_shift), the rounding half in the constant
            m.d.comb += zfull.eq(full)
            m.d.comb += self.z[r].eq(zfull[zs:zs + self._zw].as_signed())
        return m


class ActiveTSFIMM(wiring.Component):
    """Active-rule TS-FIM module (paper §4.2, eq. (7)): the 4 rules that can fire, bit-exact.

    ::

        s_i   = segment of x_i among the sorted breakpoints of input i     (segment finder)
        μ_i,j = MF_(i, slot j of s_i)(x_i),  j = 0, 1                       (2 degrees per input)
        O_r   = min(μ0_i, μ1_j),  r = 2i + j,  rule g_r = l_i·F1 + k_j      (4 strengths)
        Z_r   = rhu(Aq_g·x0 + Bq_g·x1 + Cq_g·2^N, z_shift)
        vd    = Quotient(Σ_r O_r·Z_r, Σ_r O_r)                              (same divider path)
        vd    = 0 when Σ O_r = 0, and on every cycle where out_valid = 0

    Every other rule has O_g = 0 (at most two MFs per input are non-zero at any value, checked
    exactly at construction by :func:`golden.active.check_active`), so ``Σ_r O_r·Z_r`` and
    ``Σ_r O_r`` are the integers A and B of :class:`hdl_gen.tsfimm.TSFIMM` and vd is the same,
    bit for bit.

    Parameters
    ----------
    plan : golden.plan.TSFIMPlan
    arch : str
        ``"oneshot"`` (cuts ``("out",)``, latency 1) or ``"pipeline"``
        (``("in", "mfm", "om", "out")``, latency 4).
    stages : tuple of str or None
        Explicit cuts, an ordered subset of :func:`active_cuts` (``plan``, ``divider``);
        overrides ``arch``. :func:`place_active` chooses them for a clock on a target.
    divider : str
        Divider of the quotient (:data:`hdl_gen.quotient.DIVIDERS`): ``"binary32"`` (default,
        the paper's FP2F → FDiv → F2FP) or ``"fixed"``.

    Attributes
    ----------
    in_valid, x0, x1 : In
    out_valid, vd : Out
        As :class:`hdl_gen.tsfimm.TSFIMM`.
    seg0, seg1, mu0, mu1, z, o, a, num, den, a_f32, b_f32, q_f32, den_zero : Signal or list
        Intermediate signals; :meth:`probe_delay` gives their delay from the inputs.

    Notes
    -----
    Latency ``len(stages)`` (1 one-shot, 4 pipeline, as the TS-FIMM); initiation interval 1.

    Cost: **4 multipliers** (the weighted products O_r·Z_r, (N+1) × Wz bits; with ``wm_pp`` each
    split in 17-bit tiles of Z) whatever F0·F1 (the TS-FIMM: F0·F1), plus 8 when the
    consequents are not shift-add (:class:`ActiveConsequents`); K0 + K1 constant comparators
    (K_i breakpoints inside (−1, 1)); 2 + 2 ramps (one per slot and distinct slope; one each for
    the paper's controller); constant tables indexed by the segments and by (l, k); 4 consequent
    adders; 3 + 3 adders (NM, DM); the quotient of :class:`hdl_gen.quotient.QuotientPath` on the
    4-term formats (:func:`quotient_plan`). Stages: ``len(stages)``, at most
    ``len(active_cuts(plan, divider))``.
    """

    def __init__(self, *, plan, arch="oneshot", stages=None, divider="binary32"):
        self._plan = _check_plan(plan)
        if arch not in ARCH_STAGES:
            raise ValueError(f"arch must be one of {', '.join(map(repr, ARCH_STAGES))}, "
                             f"not {arch!r}")
        if divider not in DIVIDERS:
            raise ValueError(f"divider must be one of {', '.join(map(repr, DIVIDERS))}, "
                             f"not {divider!r}")
        check_active(plan)
        self._arch = arch
        self._cuts = active_cuts(plan, divider)
        self._stages = ARCH_STAGES[arch] if stages is None else check_stages(stages, self._cuts)
        self._wm_bounds = _wm_range(plan)
        # the quotient sees the formats of the 4-term sums (narrower than the F0·F1-term ones)
        self._qplan = quotient_plan(plan)
        qcuts = quotient_cuts(self._qplan, divider)
        self._path = QuotientPath(plan=self._qplan, divider=divider,
                                  stages=tuple(s for s in self._stages if s in qcuts))
        self._cons_multipliers = 0 if consequent_mode(plan) == "shift-add" else 8
        v = plan.x.width
        super().__init__({"in_valid": In(1), "x0": In(signed(v)), "x1": In(signed(v)),
                          "out_valid": Out(1), "vd": Out(signed(plan.vd.width))})
        seg0, seg1 = segments(plan)
        mu = unsigned(plan.mu.width)
        zw = max(r.z.width for r in plan.rules)
        lo, hi = self._wm_bounds
        self.seg0 = Signal(range(seg0.count), name="seg0")
        self.seg1 = Signal(range(seg1.count), name="seg1")
        self.mu0 = [Signal(mu, name=f"mu0_{j}") for j in (0, 1)]
        self.mu1 = [Signal(mu, name=f"mu1_{j}") for j in (0, 1)]
        self.z = [Signal(signed(zw), name=f"z_{r}") for r in range(_TERMS)]
        self.o = [Signal(mu, name=f"o_{r}") for r in range(_TERMS)]
        self.a = [Signal(signed(bits_for_range(lo, hi, signed=True)), name=f"a_{r}")
                  for r in range(_TERMS)]
        self.num = Signal(signed(self._qplan.num.width), name="num")
        self.den = Signal(unsigned(self._qplan.den.width), name="den")
        self.a_f32 = self._path.a_f32
        self.b_f32 = self._path.b_f32
        self.q_f32 = self._path.q_f32
        self.den_zero = self._path.den_zero

    @property
    def plan(self) -> TSFIMPlan:
        return self._plan

    @property
    def arch(self) -> str:
        """``"oneshot"``, ``"pipeline"``, or ``"custom"``."""
        for name, cuts in ARCH_STAGES.items():
            if cuts == self._stages:
                return name
        return "custom"

    @property
    def stages(self) -> tuple:
        return self._stages

    @property
    def cuts(self) -> tuple:
        """Every cut point of this plan and divider (:func:`active_cuts`)."""
        return self._cuts

    @property
    def divider(self) -> str:
        return self._path.divider

    @property
    def rules(self) -> str:
        """``"active"``."""
        return "active"

    @property
    def latency(self) -> int:
        """Clock cycles from a sample on the inputs to its result on ``vd``."""
        return latency(self._stages)

    @property
    def multipliers(self) -> int:
        """Hardware multipliers: 4 weighted products (+ 8 for run-time consequents)."""
        return _TERMS + self._cons_multipliers

    def probe_delay(self, name: str) -> int:
        """Clock cycles from the inputs to the probe ``name`` (see :data:`PROBES`)."""
        if name not in PROBES:
            raise ValueError(f"probe must be one of {', '.join(PROBES)}, not {name!r}")
        if name in ("a_f32", "b_f32", "den_zero", "q_f32"):
            return delay_to(self._cuts, self._stages, self._path.probe_cut(name))
        return delay_to(self._cuts, self._stages, PROBES[name])

    def elaborate(self, platform):
        m = Module()
        plan = self._plan
        cut = lambda name, data: register_cut(m, name, name in self._stages, data)

        data = cut("in", {"valid": self.in_valid, "x0": self.x0, "x1": self.x1})

        # segment finders: s_i = #{breakpoints p inside (-1, 1) : x_i >= p}; beside them the
        # consequents' shift-add products (registered inside the consequents at "seg")
        seg0, seg1 = segments(plan)
        m.submodules.find0 = f0 = SegmentFinder(segments=seg0, n=plan.n)
        m.submodules.find1 = f1 = SegmentFinder(segments=seg1, n=plan.n)
        m.d.comb += [f0.x.eq(data["x0"]), f1.x.eq(data["x1"]),
                     self.seg0.eq(f0.seg), self.seg1.eq(f1.seg)]
        m.submodules.cons = cons = ActiveConsequents(plan=plan, lead="seg" in self._stages)
        m.d.comb += [cons.x0.eq(data["x0"]), cons.x1.eq(data["x1"])]
        data = cut("seg", {"valid": data["valid"], "x0": data["x0"], "x1": data["x1"],
                           "seg0": self.seg0, "seg1": self.seg1})

        # the two active degrees of each input (registers inside at mfm_d, mfm_r), and the
        # consequents of the four rules (their sums registered at mfm_d)
        inner = tuple(c for c, s in (("delta", "mfm_d"), ("round", "mfm_r")) if s in self._stages)
        m.submodules.deg0 = d0 = ActiveDegrees(plan=plan, input_index=0, cuts=inner)
        m.submodules.deg1 = d1 = ActiveDegrees(plan=plan, input_index=1, cuts=inner)
        m.d.comb += [d0.x.eq(data["x0"]), d0.seg.eq(data["seg0"]),
                     d1.x.eq(data["x1"]), d1.seg.eq(data["seg1"])]
        m.d.comb += [self.mu0[j].eq(d0.mu[j]) for j in (0, 1)]
        m.d.comb += [self.mu1[j].eq(d1.mu[j]) for j in (0, 1)]
        m.d.comb += [cons.l[j].eq(d0.mf[j]) for j in (0, 1)]
        m.d.comb += [cons.k[j].eq(d1.mf[j]) for j in (0, 1)]
        side = {"valid": data["valid"]}
        side.update({f"z_{r}": cons.z[r] for r in range(_TERMS)})
        side = cut("mfm_r", cut("mfm_d", side))
        m.d.comb += [self.z[r].eq(side[f"z_{r}"]) for r in range(_TERMS)]
        nxt = {"valid": side["valid"]}
        nxt.update({f"mu0_{j}": self.mu0[j] for j in (0, 1)})
        nxt.update({f"mu1_{j}": self.mu1[j] for j in (0, 1)})
        nxt.update({f"z_{r}": self.z[r] for r in range(_TERMS)})
        data = cut("mfm", nxt)

        # OM: O_r = min(μ0_i, μ1_j), r = 2i + j
        for r in range(_TERMS):
            i, j = divmod(r, 2)
            a, b = data[f"mu0_{i}"], data[f"mu1_{j}"]
            m.d.comb += self.o[r].eq(Mux(a < b, a, b))
        nxt = {"valid": data["valid"]}
        nxt.update({f"o_{r}": self.o[r] for r in range(4)})
        nxt.update({f"z_{r}": data[f"z_{r}"] for r in range(4)})
        data = cut("om", nxt)

        # WM: a_r = O_r·Z_r, the 4 multipliers (as Σ_j O_r·Z_r[tile j]·2^(17 j) with wm_pp)
        if "wm_pp" in self._stages:
            pp = {"valid": data["valid"]}
            pp.update({f"o_{r}": data[f"o_{r}"] for r in range(_TERMS)})
            for r in range(_TERMS):
                z = data[f"z_{r}"]
                width = len(z)
                for j, lo in enumerate(range(0, width, TILE_BITS)):
                    hi = min(width, lo + TILE_BITS)
                    tile = z[lo:hi].as_signed() if hi == width else z[lo:hi]
                    sig = Signal(signed(plan.o.width + (hi - lo) + 1), name=f"pp_{r}_{j}")
                    # partial product O_r·Z_r[lo:hi] (the top tile signed)
                    m.d.comb += sig.eq(data[f"o_{r}"] * tile)
                    pp[f"pp_{r}_{j}"] = sig
            pp = cut("wm_pp", pp)
            for r in range(_TERMS):
                total = 0
                for j, lo in enumerate(range(0, len(self.z[r]), TILE_BITS)):
                    total = total + (pp[f"pp_{r}_{j}"] << lo)
                # a_r = Σ_j pp_j·2^(17 j)
                m.d.comb += self.a[r].eq(total[:len(self.a[r])].as_signed())
            data = pp
        else:
            for r in range(_TERMS):
                product = data[f"o_{r}"] * data[f"z_{r}"]
                m.d.comb += self.a[r].eq(product[:len(self.a[r])].as_signed())
        nxt = {"valid": data["valid"]}
        nxt.update({f"o_{r}": data[f"o_{r}"] for r in range(_TERMS)})
        nxt.update({f"a_{r}": self.a[r] for r in range(_TERMS)})
        data = cut("wm_p", cut("wm", nxt))

        # NM: A = Σ a_r, DM: B = Σ O_r, pairwise (a cut t1 after the first level)
        one = 1 << plan.o.frac_bits
        lo, hi = self._wm_bounds
        wl1 = bits_for_range(2 * lo, 2 * hi, signed=True)
        nm1 = [Signal(signed(wl1), name=f"nm_l1_{j}") for j in (0, 1)]
        dm1 = [Signal(unsigned(bits_for_range(0, 2 * one, signed=False)), name=f"dm_l1_{j}")
               for j in (0, 1)]
        for j in (0, 1):
            # level 1: a_2j + a_2j+1, O_2j + O_2j+1
            m.d.comb += [nm1[j].eq(data[f"a_{2 * j}"] + data[f"a_{2 * j + 1}"]),
                         dm1[j].eq(data[f"o_{2 * j}"] + data[f"o_{2 * j + 1}"])]
        data = cut("t1", {"valid": data["valid"], "nm0": nm1[0], "nm1": nm1[1],
                          "dm0": dm1[0], "dm1": dm1[1]})
        m.d.comb += [self.num.eq(data["nm0"] + data["nm1"]),
                     self.den.eq(data["dm0"] + data["dm1"])]
        data = cut("sum", {"valid": data["valid"], "num": self.num, "den": self.den})

        # the quotient: vd = A / B in [sV.N], 0 when B = 0 (cuts fp2f, div)
        valid, vd = self._path.build(m, data["valid"], data["num"], data["den"])

        # output: vd = 0 on invalid slots
        data = cut("out", {"valid": valid, "vd": Mux(valid, vd, 0)})
        m.d.comb += [self.out_valid.eq(data["valid"]), self.vd.eq(data["vd"])]
        return m


def make_tsfimm(*, plan, rules="all", **kwargs):
    """The TS-FIMM core of ``rules``: :class:`hdl_gen.tsfimm.TSFIMM` for ``"all"`` (the default),
    :class:`ActiveTSFIMM` for ``"active"``; the other keywords go to the class. For the plan of
    a general system (:class:`golden.general.plan.GeneralPlan`) the general machine:
    :class:`hdl_gen.general.GeneralTSFIM` or :class:`hdl_gen.general_active.ActiveGeneralTSFIM`."""
    from golden.general.plan import GeneralPlan

    if rules not in RULES:
        raise ValueError(f"rules must be one of {', '.join(RULES)}, not {rules!r}")
    if isinstance(plan, GeneralPlan):
        if rules == "all":
            from .general import GeneralTSFIM as cls
        else:
            from .general_active import ActiveGeneralTSFIM as cls
        return cls(plan=plan, **kwargs)
    if rules == "all":
        from .tsfimm import TSFIMM
        cls = TSFIMM
    else:
        check_active(plan)                       # before an elaboratable exists
        cls = ActiveTSFIMM
    unit = cls.__new__(cls, src_loc_at=1)        # attribute the instance to the caller
    unit.__init__(plan=plan, **kwargs)
    return unit
