"""Input processing module (IPM, paper §4.1): error, error difference and the two gains.

The gains Kp and Ki are constants of the generated hardware, so their products are built as
shift-and-add networks from the canonical signed-digit (CSD) form of the constant, and the
saturation to [sV.N] is decided by two comparisons with constants before the multiply: only the
narrow band of inputs whose product does not saturate goes through the adders. No multiplier
(DSP block) is spent on either gain. A retunable core's gains are fields instead
(``--tunable all``, :class:`IPM` ``fields``): then each is a multiplier.
"""

from __future__ import annotations

from amaranth.hdl import Const, Module, Mux, Signal, signed, unsigned
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from golden.plan import GeneralControllerPlan, IPMPlan, SatConstProduct

from .carry import fused, masked_sub_cells
from .dsp import primitives_enabled
from .constmul import adder_count, const_mul, csd_digits, rhu
from .mux import select
from .pipeline import check_reset, check_stages, register_cut
from .variants import latency

__all__ = ["IPM_CUTS", "STATES", "SatConstProduct", "sat_const_product", "IPM", "ipm_segments",
           "with_ipm", "IPMGains", "ipm_gains"]


def _adders(plan: SatConstProduct) -> int:
    """Adders/subtractors of the shift-add network: CSD digits of k minus one, or 0."""
    return adder_count(plan.k) if plan.needs_product else 0


class IPMGains:
    """The gains of an IPM that serves several controllers (``--channels C`` with per-channel
    kp, ki from ``[[fuzzypi.channels]]``, docs/channels.md): the distinct
    :class:`~golden.plan.SatConstProduct` of each gain, first come first, and per channel the
    index of its own.

    Each distinct gain is its own shift-add network (the constants are known when the core is
    generated); a sample's channel selects the result of its own. One channel, or channels that
    share a gain, have one network and no selection: the IPM is then today's.

    Attributes
    ----------
    x0, x1 : tuple of SatConstProduct
        The distinct Kp·ED and Ki·E gains.
    x0_index, x1_index : tuple of int
        Per channel, the index of its gain in ``x0`` / ``x1``.
    """

    def __init__(self, ipm_plans):
        ipm_plans = tuple(ipm_plans)
        if not ipm_plans or not all(isinstance(p, IPMPlan) for p in ipm_plans):
            raise TypeError(f"ipm_plans must be IPMPlans (one per channel), not {ipm_plans!r}")
        first = ipm_plans[0]
        for c, p in enumerate(ipm_plans):
            if (p.y, p.e, p.ed, p.x) != (first.y, first.e, first.ed, first.x):
                raise ValueError(f"channel {c}: its IPM formats differ from channel 0's; the "
                                 f"channels of one core share the IPM's formats (one ymax)")
        for name in ("x0", "x1"):
            distinct, index = [], []
            for p in ipm_plans:
                sp = getattr(p, f"{name}_gain")
                if sp not in distinct:
                    distinct.append(sp)
                index.append(distinct.index(sp))
            setattr(self, name, tuple(distinct))
            setattr(self, f"{name}_index", tuple(index))

    @property
    def lanes(self):
        """``(len(x0), len(x1))``: the shift-add networks of each gain."""
        return len(self.x0), len(self.x1)


def ipm_gains(ipm_plans) -> IPMGains:
    """The :class:`IPMGains` of one IPM plan per channel (or one plan)."""
    return IPMGains((ipm_plans,) if isinstance(ipm_plans, IPMPlan) else ipm_plans)


def _sel_shape(lanes):
    """Width of the index that selects one of ``lanes`` gains."""
    return unsigned(max(1, (lanes - 1).bit_length()))


def sat_const_product(m, value, plan, name):
    """Build ``sat(rhu(k·value, s), lo, hi)`` into ``m`` by comparisons and a shift-add network.

    Parameters
    ----------
    m : Module
        Module the logic is added to (combinational domain).
    value : Value
        Signed input whose range is ``[plan.v_min, plan.v_max]``.
    plan : golden.plan.SatConstProduct
        Constants, thresholds and the formats of the band and the product.
    name : str
        Prefix of the internal signal names.

    Returns
    -------
    Value
        The result, exact in ``signed(bits_for_range(plan.lo, plan.hi))``.
    """
    if plan.needs_product:
        band = Signal(plan.band.shape(), name=f"{name}_band")
        m.d.comb += band.eq(value[:plan.band.width].as_signed())
        # k·v = ((k >> tz)·band) << tz, shift-add over the CSD digits of k >> tz
        odd = plan.k >> plan.tz
        prod = Signal(plan.product.shape(), name=f"{name}_prod")
        m.d.comb += prod.eq(const_mul(band, odd))
        # rhu(k·v, s) on the band (it cannot saturate there)
        if plan.tz >= plan.shift:
            mid = prod << (plan.tz - plan.shift)
        else:
            mid = rhu(prod, plan.shift - plan.tz)
    else:
        mid = 0              # k = 0, or every v != 0 saturates (e.g. Kp = 2000 at N <= 10)
    # sat(·, lo, hi): decided by the thresholds on the input, before the product
    sel_lo = None if plan.v_lo is None else value <= plan.v_lo
    sel_hi = None if plan.v_hi is None else value >= plan.v_hi
    result = mid
    if sel_lo is not None:
        result = Mux(sel_lo, plan.lo, result)
    if sel_hi is not None:
        result = Mux(sel_hi, plan.hi, result)
    return result


#: Where the previous error is kept: the IPM's own register, or outside (an input port).
STATES = ("register", "port")

#: Levels of the gains' shift-add trees that can be cut (a tree shallower than a cut level
#: gets a plain register there).
IPM_TREE_LEVELS = 4

#: Register cut points of the IPM, in order: after E (``ipm_y``), after E and ED, after level j
#: of the gains' balanced shift-add trees, after the rounded products (before the saturation).
IPM_CUTS = ("ipm_y", "ipm_e",) + tuple(f"ipm_m{j}" for j in range(1, IPM_TREE_LEVELS + 1)) + ("ipm_p",)


def _gain_stages(value, plan: SatConstProduct):
    """The gain ``sat(rhu(k·v, s))`` in stages for a pipelined IPM.

    Returns ``(terms, finish)``: ``terms`` the signed shifted copies of the band of ``value``
    (summed pairwise, level by level, by the caller) and ``finish(prod) -> mid`` the rounding.
    """
    if not plan.needs_product:
        return [Const(0, signed(1))], lambda prod: Const(0, signed(1))
    band = value[:plan.band_width].as_signed()
    odd = plan.k >> plan.tz
    terms = [(band << sh) if sg > 0 else -(band << sh) for sh, sg in csd_digits(odd)]

    def finish(prod):
        if plan.tz >= plan.shift:
            return prod << (plan.tz - plan.shift)
        return rhu(prod, plan.shift - plan.tz)
    return terms, finish


def _field_stages(value, k, shift: int, tile=None):
    """The gain ``sat(rhu(k·v, s))`` of a field ``k`` (``--tunable all``, docs/tunable.md):
    ``(terms, finish)`` as :func:`_gain_stages`, the terms the product ``v·k`` (one
    multiplier; ``shift`` < 0 a left shift of it) or, with ``tile`` bits (an ECP5 layout,
    :func:`hdl_gen.general_timing.tile_bits`), its tile products, each one 18 x 18 block,
    that the tree levels add."""
    if tile is None:
        terms = [value * k]
    else:
        from .general_timing import _slice, _tiles

        terms = [(_slice(value, alo, ahi, asg) * _slice(k, blo, bhi, bsg)) << (alo + blo)
                 for alo, ahi, asg in _tiles(len(value), True, tile)
                 for blo, bhi, bsg in _tiles(len(k), False, tile)]

    def finish(prod):
        return prod << -shift if shift <= 0 else rhu(prod, shift)
    return terms, finish


def _clamp(value, lo: int, hi: int):
    """``sat(value, lo, hi)`` by two comparisons of ``value`` (a gain whose factor is a field:
    no thresholds on the input can be known)."""
    return Mux(value < lo, lo, Mux(value > hi, hi, value))


def _field_tiles(plan, fields, tile) -> int:
    """Tile products of the wider gain field's product (1 without tiles)."""
    if tile is None:
        return 1
    from .general_timing import _tiles

    return max(len(_tiles(w, True, tile)) for w in (plan.ed.width, plan.e.width)) \
        * len(_tiles(fields.gain_bits, False, tile))


def ipm_segments(cplan, d, fields=None, tile=None) -> dict:
    """``{cut: ns}``: the estimated delay of the IPM's logic closed by each of its cuts
    (:data:`IPM_CUTS`) and, under ``"in"``, by the TS-FIMM's input register after it, on the
    delay model ``d`` (:class:`hdl_gen.timing.DelayModel`); ``cplan`` is the Fuzzy-PI's
    :class:`golden.plan.GeneralControllerPlan`, or one per channel (their gains,
    :class:`IPMGains`); ``fields`` the :class:`golden.general.tunable.PIFormats` of an IPM
    whose gains are fields (None: constants), ``tile`` their products' operand tile."""
    plans = (cplan,) if isinstance(cplan, GeneralControllerPlan) else tuple(cplan)
    p = plans[0].ipm
    gains = ipm_gains(q.ipm for q in plans)
    # the saturating gain products of the plans (golden.plan.SatConstProduct)
    sps = gains.x0 + gains.x1
    # E = YSP − Y, then ED = E − E_prev (one segment each, or both in ipm_e)
    seg = {"ipm_y": d.add(p.e.width), "ipm_e": d.add(p.ed.width)}
    if fields is not None:
        # the products v·k of a gain field: its tile products (a multiplier each), then the
        # levels that add them; rhu; the saturation's comparisons of the rounded product,
        # then its multiplexers
        width = p.ed.width + fields.gain_bits + 1
        tiles = _field_tiles(p, fields, tile)
        seg["ipm_m1"] = d.mul_ns + (d.add(width) if tile is None and (
            p.ed.width > d.mul_a or fields.gain_bits >= d.mul_b) else 0.0)
        for j in range(2, IPM_TREE_LEVELS + 1):
            seg[f"ipm_m{j}"] = d.add(width) if tiles > 1 << (j - 2) else 0.0
        seg["ipm_p"] = d.add(width)
        seg["in"] = d.add(width) + d.lut(2)
        return seg
    depth = max((adder_count(sp.k).bit_length() if sp.needs_product else 0) for sp in sps)
    width = max(sp.band_width + (sp.k >> sp.tz).bit_length() for sp in sps)
    for j in range(1, IPM_TREE_LEVELS + 1):
        # one level of the balanced shift-add trees (nothing past the deeper tree's root)
        seg[f"ipm_m{j}"] = d.add(width) if j <= depth else 0.0
    # E = YSP − Y, ED = E − E_prev; tree levels; rhu; the saturation (into "in"), and the
    # selection of a channel's own gain (a 4:1 multiplexer per LUT level)
    seg["ipm_p"] = d.add(width)
    lanes = max(gains.lanes)
    seg["in"] = d.lut(2 + ((lanes - 1).bit_length() + 1) // 2)
    return seg


def with_ipm(segments, cplan, d, fields=None, tile=None):
    """The statement ``segments`` (:class:`hdl_gen.timing.Segments`) of a TS-FIM with the IPM
    of the Fuzzy-PI ``cplan`` (or one plan per channel) before it: the IPM's cuts first, and
    the logic from the IPM's last cut to the TS-FIM's input register added to that register's
    ``in`` segment (``fields``, ``tile``: as for :func:`ipm_segments`)."""
    from .timing import Segments

    ipm = ipm_segments(cplan, d, fields, tile)
    into_in = ipm.pop("in")
    cuts = tuple(ipm.items()) + tuple((c, ns + into_in if c == "in" else ns)
                                      for c, ns in segments.cuts)
    return Segments(cuts=cuts, always=segments.always, ensure=segments.ensure)


class IPM(wiring.Component):
    """Input processing module: error, error difference, the Kp and Ki gains (paper §4.1).

    Per valid sample::

        E   = YSP - Y                                   [s(M+1).N]
        ED  = E - E_prev                                [s(M+2).N]
        X0  = sat(rhu(kp_q·ED, N), -2^N, 2^N - 1)       [sV.N]
        X1  = sat(rhu(ki_q·E,  N), -2^N, 2^N - 1)       [sV.N]

    ``E_prev`` is a register holding the E of the previous valid sample; it loads E on every
    clock with ``in_valid = 1``, holds otherwise and resets to 0.

    Latency ``len(cuts)``, 0 by default: ``x0``, ``x1``, ``e``, ``ed`` and ``out_valid``
    (= ``in_valid``) are then combinational functions of the inputs and ``E_prev``. The cuts
    (:data:`IPM_CUTS`) register E alone (``ipm_y``: ``E_prev`` and ED then follow that
    register, so ``ed`` lags ``e`` by a cycle), E, ED (``ipm_e``), level j of the gains' shift-add trees
    (``ipm_m<j>``; with any cut the trees are balanced) and the rounded products before their
    saturation (``ipm_p``); ``E_prev`` still loads E on the clock that takes the sample, so the
    arithmetic is unchanged and only delayed.

    Cost: two subtractors, one register of M + 1 bits, no multiplier. Each gain is two
    comparisons with constants that select ±1 when the product saturates, and a shift-add
    network over the CSD digits of the constant (``kp_adders`` / ``ki_adders`` adders) working
    only on the narrow band of inputs whose product does not saturate. Kp = 2000 is
    2^N·2^4·(2^7 - 2^2 + 1): two adders, or none at N <= 10, where every ED != 0 saturates.

    Parameters
    ----------
    plan : IPMPlan
        Widths and constants (``make_system_plan(system).ipm``, ``golden.general.plan``).
    cuts : tuple of str
        Register cuts, an ordered subset of :data:`IPM_CUTS`; default none.
    reset : str
        ``"all"`` (default) or ``"control"``: the data registers of the cuts carry no reset,
        the valid strobes and the state still do (:data:`hdl_gen.pipeline.RESETS`; the
        generator's choice for a design placed for a target clock). With ``"control"``
        ``E_prev`` is reset-less and a flip-flop ``e_fresh`` (set by the reset, cleared by a
        valid sample) makes ED read it as 0: the same outputs on every valid sample, the
        reset's net at one flip-flop here instead of M + 1.
    state : str
        ``"register"`` (default): ``E_prev`` is the register described above. ``"port"``: no
        register; ``E_prev`` is read from the input port ``e_prev`` in the cycle that takes the
        sample (the caller keeps the state, e.g. one per channel in a memory,
        :class:`hdl_gen.channels.ChannelFuzzyPI`), and ``e`` is the E to store.
    target : str or None
        The device a design placed for a clock is placed for: with ``"ecp5"`` and
        ``reset="control"`` the flag ``e_fresh`` clears E_prev inside ED's carry chain
        (:class:`hdl_gen.carry.MaskedSub`'s cells) rather than in a LUT before it. Default None.

    Attributes
    ----------
    in_valid : In(1)
    ysp, y : In(signed(M))
        Set point and plant output, [sM.N].
    out_valid : Out(1)
    x0, x1 : Out(signed(N + 1))
        Inputs of the TS-FIM, [sV.N].
    e : Out(signed(M + 1))
    ed : Out(signed(M + 2))
    e_prev : In(signed(M + 1))
        Only with ``state="port"``.
    x0_sel, x1_sel : In(unsigned(ceil(log2 L)))
        Only with ``gains`` of L > 1 distinct Kp (Ki) gains: which one the sample in
        ``in_valid`` uses (its channel's index, :class:`IPMGains`).
    kp, ki : In(unsigned(gain_bits))
        Only with ``fields``: the gains kp_q, ki_q (units 2^-N) of the sample in ``in_valid``,
        read in the cycle that takes it and carried through the cuts with it.

    With ``fields`` (a :class:`golden.general.tunable.PIFormats`: ``--tunable all``,
    docs/tunable.md) the gains are not constants but the ports ``kp``, ``ki``: each gain is
    then a multiplier ``v·k``, its rounding ``rhu(·, s)`` (``s`` = ``fields.shifts``) and a
    saturation by two comparisons of the rounded product (the thresholds on the input
    depend on k). The same arithmetic; one multiplier per gain (after ``ipm_e``).
    """

    def __init__(self, *, plan, cuts=(), reset="all", state="register", gains=None,
                 fields=None, tile=None, target=None):
        if not isinstance(plan, IPMPlan):
            raise TypeError(f"plan must be an IPMPlan (make_system_plan(system).ipm), not {plan!r}")
        self._plan = plan
        self._target = target
        self._cuts = check_stages(cuts, IPM_CUTS, what="cuts")
        self._reset = check_reset(reset)
        if gains is None:
            gains = ipm_gains(plan)
        if not isinstance(gains, IPMGains):
            raise TypeError(f"gains must be an IPMGains (ipm_gains of the channels' IPM "
                            f"plans), not {gains!r}")
        if any((sp.lo, sp.hi) != (plan.x.min_int, plan.x.max_int)
               for sp in gains.x0 + gains.x1):
            raise ValueError(f"gains must saturate to plan's x format {plan.x}")
        self._gains = gains
        self._x0_plan = gains.x0[0]
        self._x1_plan = gains.x1[0]
        if state not in STATES:
            raise ValueError(f"state must be one of {', '.join(STATES)}, not {state!r}")
        self._state = state
        members = {
            "in_valid": In(1),
            "ysp": In(plan.y.shape()),
            "y": In(plan.y.shape()),
            "out_valid": Out(1),
            "x0": Out(plan.x.shape()),
            "x1": Out(plan.x.shape()),
            "e": Out(plan.e.shape()),
            "ed": Out(plan.ed.shape()),
        }
        if state == "port":
            members["e_prev"] = In(plan.e.shape())
        for name, lanes in zip(("x0_sel", "x1_sel"), gains.lanes):
            if lanes > 1:
                members[name] = In(_sel_shape(lanes))
        if fields is not None:
            if max(gains.lanes) > 1:
                raise ValueError("fields: the gains are fields, so there are no distinct "
                                 "constant gains to select")
            if fields.n != plan.n or fields.y_bits != plan.y.width:
                raise ValueError(f"fields {fields} are not this plan's (N = {plan.n}, "
                                 f"M = {plan.y.width})")
            members.update(kp=In(unsigned(fields.gain_bits)),
                           ki=In(unsigned(fields.gain_bits)))
        self._fields = fields
        self._tile = tile
        super().__init__(members)

    @property
    def plan(self):
        """The :class:`~golden.plan.IPMPlan`."""
        return self._plan

    @property
    def latency(self):
        """Clock edges from a sample to its x0, x1: ``len(cuts)`` (0: combinational)."""
        return latency(self._cuts)

    @property
    def cuts(self):
        """The enabled register cuts."""
        return self._cuts

    @property
    def gains(self):
        """The :class:`IPMGains`: one Kp and one Ki gain, or a channel core's distinct ones."""
        return self._gains

    @property
    def x0_plan(self):
        """:class:`~golden.plan.SatConstProduct` of the Kp gain (``plan.x0_gain``)."""
        return self._x0_plan

    @property
    def x1_plan(self):
        """:class:`~golden.plan.SatConstProduct` of the Ki gain (``plan.x1_gain``)."""
        return self._x1_plan

    @property
    def kp_adders(self):
        """Adders of the Kp shift-add networks (CSD digits of kp_q minus one, or 0; summed
        over a channel core's distinct gains)."""
        return sum(_adders(sp) for sp in self._gains.x0)

    @property
    def ki_adders(self):
        """Adders of the Ki shift-add networks."""
        return sum(_adders(sp) for sp in self._gains.x1)

    def _lanes(self, g, value):
        """``[(lane, value, plan)]`` of gain ``g`` (``"kp"``: x0, ``"ki"``: x1): one lane per
        distinct gain, the first named ``g`` (the one-gain IPM's names), the others ``g1``..."""
        sps = self._gains.x0 if g == "kp" else self._gains.x1
        return [(g if j == 0 else f"{g}{j}", value, sp) for j, sp in enumerate(sps)]

    def _sels(self):
        """``{gain: its x*_sel port}`` for the gains with more than one lane."""
        return {g: getattr(self, port) for g, port in (("kp", "x0_sel"), ("ki", "x1_sel"))
                if hasattr(self, port)}

    def _combinational_gains(self, m, first):
        """The gains of an IPM without cuts, into ``m`` (``first``: the sample's values, its
        selects or gain fields)."""
        plan, fields = self._plan, self._fields
        # X0 = sat(rhu(kp_q·ED, N), -2^N, 2^N - 1), X1 = sat(rhu(ki_q·E, N), -2^N, 2^N - 1)
        # (each distinct gain's own network, the sample's selected)
        for x, g, value, suffix in ((self.x0, "kp", self.ed, "ed"),
                                    (self.x1, "ki", self.e, "e")):
            if fields is not None:
                # sat(rhu(v·k, s)): a multiplier by the field
                terms, finish = _field_stages(value, first[f"{g}_k"], fields.shifts[g == "ki"])
                m.d.comb += x.eq(_clamp(finish(terms[0]), plan.x.min_int, plan.x.max_int))
                continue
            results = [sat_const_product(m, v, sp, f"{lane}_{suffix}")
                       for lane, v, sp in self._lanes(g, value)]
            m.d.comb += x.eq(select(first[f"{g}_sel"], results) if len(results) > 1
                             else results[0])
        m.d.comb += self.out_valid.eq(self.in_valid)
        return m

    def _thresholds(self, m, g, value, sp):
        """``{g_lo: value <= v_lo, g_hi: value >= v_hi}``, the saturation's decisions on the
        input of gain lane ``g`` (those it has). Placed for a target of :mod:`hdl_gen.carry`
        each is the sign of a subtraction, one carry chain into its register: Yosys maps a
        comparison with a constant to a chain and a LUT5 after it (measured on the active
        Fuzzy-PI placed for 200 MHz on ECP5, Ki's ``value <= v_lo``: 5.02 ns, 1.20 of them
        the net from the chain's end to that LUT)."""
        flags = {}
        for flag, bound in (("lo", sp.v_lo), ("hi", sp.v_hi)):
            if bound is None:
                continue
            if not fused(self._target):
                flags[f"{g}_{flag}"] = value <= bound if flag == "lo" else value >= bound
                continue
            # value <= v_lo: value − (v_lo + 1) < 0; value >= v_hi: value − v_hi >= 0
            k = bound + 1 if flag == "lo" else bound
            diff = Signal(signed(max(len(value), k.bit_length() + 1) + 1),
                          name=f"{g}_{flag}_diff")
            m.d.comb += diff.eq(value - k)
            flags[f"{g}_{flag}"] = diff[-1] if flag == "lo" else ~diff[-1]
        return flags

    def _ed(self, m, e, prev, fresh):
        """ED = E − E_prev; with the flag ``fresh`` (control-only reset) E_prev reads as 0
        while it is set: on ECP5 inside the subtraction's carry chain, else a multiplexer."""
        if fresh is not None and fused(self._target) and primitives_enabled():
            w = len(self.ed)
            a, b = Signal(w, name="ed_a"), Signal(w, name="ed_b")
            m.d.comb += [a.eq(e.as_signed()), b.eq(prev.as_signed())]
            masked_sub_cells(m, a=a, b=b, zero=fresh, s=self.ed)
            return
        if fresh is not None:
            prev = Mux(fresh, 0, prev)          # E_prev as if reset
        m.d.comb += self.ed.eq(e - prev)

    def elaborate(self, platform):
        m = Module()
        plan = self._plan
        cut = lambda name, d: register_cut(m, name, name in self._cuts, d, reset=self._reset)
        port = self._state == "port"
        e_prev = self.e_prev if port else Signal(plan.e.shape(), name="e_prev",
                                                 reset_less=self._reset == "control")
        # control-only reset: E_prev itself is reset-less, and one flag that the reset sets
        # stands for E_prev = 0 until the first valid sample (the reset's net reaches one
        # flip-flop of the IPM instead of E_prev's M + 1; measured on the Fuzzy-PI of all
        # rules placed for 150 MHz on ECP5: 6.51 ns of net from the reset's register to them)
        fresh = None
        if not port and self._reset == "control":
            fresh = Signal(init=1, name="e_fresh")

        # the index of the sample's own gain (a channel core's distinct gains), or its gain
        # fields, go with it
        sels = {f"{g}_sel": v for g, v in self._sels().items()}
        fields = self._fields
        if fields is not None:
            sels = {"kp_k": self.kp, "ki_k": self.ki}
        # E = YSP - Y (with the cut ipm_y, E_prev and ED follow its register)
        m.d.comb += self.e.eq(self.ysp - self.y)
        # ED = E - E_prev (a state read from the port goes with its sample through the cut)
        first = cut("ipm_y", {"valid": self.in_valid, "e": self.e}
                    | ({"e_prev": e_prev} if port else {}) | sels)
        self._ed(m, first["e"], first.get("e_prev", e_prev), fresh)
        if not port:
            # E_prev <= E on a valid sample
            with m.If(first["valid"]):
                m.d.sync += e_prev.eq(first["e"])
                if fresh is not None:
                    m.d.sync += fresh.eq(0)

        if not self._cuts:
            return self._combinational_gains(m, first)
        data = cut("ipm_e", {"valid": first["valid"], "e": first["e"], "ed": self.ed}
                   | {k: first[k] for k in sels})
        # X0 = sat(rhu(kp_q·ED, N), -2^N, 2^N - 1), X1 = sat(rhu(ki_q·E, N), -2^N, 2^N - 1):
        # the saturation selects from the input, the products as balanced shift-add trees
        gains = {"kp": self._lanes("kp", data["ed"]), "ki": self._lanes("ki", data["e"])}
        lanes = [lane for g in gains.values() for lane in g]
        # (a gain field goes no further than its product, formed before the first level)
        state = {"valid": data["valid"]} | {k: data[k] for k in sels if not k.endswith("_k")}
        finish = {}
        for g, value, sp in lanes:
            if fields is not None:
                # a gain field: the product v·k (its tile products), which the levels add
                terms, finish[g] = _field_stages(value, data[f"{g}_k"],
                                                 fields.shifts[g == "ki"], self._tile)
                state.update({f"{g}_t{j}": t for j, t in enumerate(terms)})
                continue
            terms, finish[g] = _gain_stages(value, sp)
            state.update({f"{g}_t{j}": t for j, t in enumerate(terms)})
            state.update(self._thresholds(m, g, value, sp))
        for level in range(1, IPM_TREE_LEVELS + 1):
            nxt = {k: v for k, v in state.items() if "_t" not in k}
            for g, _, _ in lanes:
                terms = [state[k] for k in sorted((k for k in state if k.startswith(f"{g}_t")),
                                                  key=lambda k: int(k.split("_t")[1]))]
                if fields is not None and level == 1:
                    # a gain field's (tile) products alone at the first level
                    nxt.update({f"{g}_t{j}": t for j, t in enumerate(terms)})
                    continue
                # one level of the tree: pairwise sums
                summed = [terms[j] + terms[j + 1] for j in range(0, len(terms) - 1, 2)]
                if len(terms) % 2:
                    summed.append(terms[-1])
                nxt.update({f"{g}_t{j}": t for j, t in enumerate(summed)})
            state = cut(f"ipm_m{level}", nxt)
        out = {k: v for k, v in state.items() if "_t" not in k}
        for g, _, _ in lanes:
            # rhu(k·v, s) on the band (the sum of what the levels left: one term)
            left = [v for k, v in state.items() if k.startswith(f"{g}_t")]
            out[f"{g}_mid"] = finish[g](left[0] if len(left) == 1 else sum(left))
        state = cut("ipm_p", out)
        xs = []
        for gain, group in gains.items():
            results = []
            for g, value, sp in group:
                result = state[f"{g}_mid"]
                if fields is not None:
                    results.append(_clamp(result, sp.lo, sp.hi))
                    continue
                if sp.v_lo is not None:
                    result = Mux(state[f"{g}_lo"], sp.lo, result)
                if sp.v_hi is not None:
                    result = Mux(state[f"{g}_hi"], sp.hi, result)
                results.append(result)
            xs.append(select(state[f"{gain}_sel"], results) if len(results) > 1 else results[0])
        m.d.comb += [self.x0.eq(xs[0]), self.x1.eq(xs[1]), self.out_valid.eq(state["valid"])]
        return m
