"""Input processing module (IPM, paper §4.1): error, error difference and the two gains.

The gains Kp and Ki are constants of the generated hardware, so their products are built as
shift-and-add networks from the canonical signed-digit (CSD) form of the constant, and the
saturation to [sV.N] is decided by two comparisons with constants before the multiply: only the
narrow band of inputs whose product does not saturate goes through the adders. No multiplier
(DSP block) is spent on either gain.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from amaranth.hdl import Const, Module, Mux, Signal, signed
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from golden.formats import bits_for_range
from golden.plan import IPMPlan

from .constmul import adder_count, const_mul, csd_digits, rhu
from .pipeline import check_stages, register_cut
from .variants import latency

__all__ = ["IPM_CUTS", "SatConstProduct", "sat_const_product", "IPM"]


def _rhu_int(v, s):
    return (v + (1 << (s - 1))) >> s if s > 0 else v


@dataclass(frozen=True, kw_only=True)
class SatConstProduct:
    """Plan of ``sat(rhu(k·v, s), lo, hi)`` for an integer ``v`` in ``[v_min, v_max]``.

    The result is monotone in ``v`` (``k >= 0``), so it equals ``hi`` from ``v_hi`` up and ``lo``
    from ``v_lo`` down; only the band ``v_lo < v < v_hi`` needs the product, and the band fits
    in ``band_width`` bits. ``v_hi`` / ``v_lo`` are ``None`` when the bound is never reached.

    Parameters
    ----------
    k : int
        Constant factor, ``k >= 0``.
    shift : int
        Round-half-up shift ``s >= 0``.
    v_min, v_max : int
        Range of the variable factor; must contain 0.
    lo, hi : int
        Saturation bounds, ``lo < 0 < hi``.

    Attributes
    ----------
    v_lo, v_hi : int or None
        Thresholds: the result is ``lo`` for ``v <= v_lo`` and ``hi`` for ``v >= v_hi``.
    band_min, band_max, band_width : int
        The unsaturated inputs and the signed width that holds them.
    tz : int
        Trailing zero bits of ``k`` (a shift of the product, no logic).
    """

    k: int
    shift: int
    v_min: int
    v_max: int
    lo: int
    hi: int
    v_lo: int | None = field(init=False)
    v_hi: int | None = field(init=False)
    band_min: int = field(init=False)
    band_max: int = field(init=False)
    band_width: int = field(init=False)
    tz: int = field(init=False)

    def __post_init__(self):
        for name in ("k", "shift", "v_min", "v_max", "lo", "hi"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int):
                raise TypeError(f"{name} must be an int, not {value!r}")
        k, shift, v_min, v_max, lo, hi = self.k, self.shift, self.v_min, self.v_max, self.lo, \
            self.hi
        if k < 0:
            raise ValueError(f"k must be non-negative, not {k}")
        if shift < 0:
            raise ValueError(f"shift must be non-negative, not {shift}")
        if not v_min <= 0 <= v_max:
            raise ValueError(f"the range [v_min, v_max] must contain 0, not [{v_min}, {v_max}]")
        if not lo < 0 < hi:
            raise ValueError(f"the bounds must satisfy lo < 0 < hi, not lo={lo}, hi={hi}")
        half = (1 << (shift - 1)) if shift > 0 else 0
        v_hi = v_lo = None
        if k:
            # rhu(k v, s) >= hi  <=>  k v + half >= hi 2^s
            cand = -(-((hi << shift) - half) // k)
            if cand <= v_max:
                v_hi = max(cand, v_min)
            # rhu(k v, s) <= lo  <=>  k v <= (lo + 1) 2^s - half - 1
            cand = (((lo + 1) << shift) - half - 1) // k
            if cand >= v_min:
                v_lo = min(cand, v_max)
        band_min = v_min if v_lo is None else v_lo + 1
        band_max = v_max if v_hi is None else v_hi - 1
        for v in {band_min, band_max, 0}:
            assert lo < _rhu_int(k * v, shift) < hi, (k, shift, v)
        assert v_hi is None or _rhu_int(k * v_hi, shift) >= hi
        assert v_lo is None or _rhu_int(k * v_lo, shift) <= lo
        set_ = lambda name, value: object.__setattr__(self, name, value)
        set_("v_lo", v_lo)
        set_("v_hi", v_hi)
        set_("band_min", band_min)
        set_("band_max", band_max)
        set_("band_width", bits_for_range(band_min, band_max, signed=True))
        set_("tz", (k & -k).bit_length() - 1 if k else 0)

    @property
    def needs_product(self):
        """False when the band is ``{0}`` (or k = 0): then the result needs no adder at all."""
        return self.k != 0 and self.band_min < self.band_max

    @property
    def adders(self):
        """Adders/subtractors of the shift-add network: CSD digits of k minus one, or 0."""
        return adder_count(self.k) if self.needs_product else 0


def sat_const_product(m, value, plan, name):
    """Build ``sat(rhu(k·value, s), lo, hi)`` into ``m`` by comparisons and a shift-add network.

    Parameters
    ----------
    m : Module
        Module the logic is added to (combinational domain).
    value : Value
        Signed input whose range is ``[plan.v_min, plan.v_max]``.
    plan : SatConstProduct
        Constants and thresholds.
    name : str
        Prefix of the internal signal names.

    Returns
    -------
    Value
        The result, exact in ``signed(bits_for_range(plan.lo, plan.hi))``.
    """
    if plan.needs_product:
        band = Signal(signed(plan.band_width), name=f"{name}_band")
        m.d.comb += band.eq(value[:plan.band_width].as_signed())
        # k·v = ((k >> tz)·band) << tz, shift-add over the CSD digits of k >> tz
        odd = plan.k >> plan.tz
        prod = Signal(signed(bits_for_range(odd * plan.band_min, odd * plan.band_max,
                                            signed=True)), name=f"{name}_prod")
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


#: Levels of the gains' shift-add trees that can be cut (a tree shallower than a cut level
#: gets a plain register there).
IPM_TREE_LEVELS = 4

#: Register cut points of the IPM, in order: after E and ED, after level j of the gains'
#: balanced shift-add trees, after the rounded products (before the saturation).
IPM_CUTS = ("ipm_e",) + tuple(f"ipm_m{j}" for j in range(1, IPM_TREE_LEVELS + 1)) + ("ipm_p",)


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
    (:data:`IPM_CUTS`) register E, ED (``ipm_e``), level j of the gains' shift-add trees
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
        Widths and constants (``make_plan(spec).ipm``).
    cuts : tuple of str
        Register cuts, an ordered subset of :data:`IPM_CUTS`; default none.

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
    """

    def __init__(self, *, plan, cuts=()):
        if not isinstance(plan, IPMPlan):
            raise TypeError(f"plan must be an IPMPlan (make_plan(spec).ipm), not {plan!r}")
        self._plan = plan
        self._cuts = check_stages(cuts, IPM_CUTS, what="cuts")
        n = plan.n
        lo, hi = plan.x.min_int, plan.x.max_int
        self._x0_plan = SatConstProduct(k=plan.kp_q, shift=n, v_min=plan.ed.min_int,
                                        v_max=plan.ed.max_int, lo=lo, hi=hi)
        self._x1_plan = SatConstProduct(k=plan.ki_q, shift=n, v_min=plan.e.min_int,
                                        v_max=plan.e.max_int, lo=lo, hi=hi)
        super().__init__({
            "in_valid": In(1),
            "ysp": In(signed(plan.y.width)),
            "y": In(signed(plan.y.width)),
            "out_valid": Out(1),
            "x0": Out(signed(plan.x.width)),
            "x1": Out(signed(plan.x.width)),
            "e": Out(signed(plan.e.width)),
            "ed": Out(signed(plan.ed.width)),
        })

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
    def x0_plan(self):
        """:class:`SatConstProduct` of the Kp gain."""
        return self._x0_plan

    @property
    def x1_plan(self):
        """:class:`SatConstProduct` of the Ki gain."""
        return self._x1_plan

    @property
    def kp_adders(self):
        """Adders of the Kp shift-add network."""
        return self._x0_plan.adders

    @property
    def ki_adders(self):
        """Adders of the Ki shift-add network."""
        return self._x1_plan.adders

    def elaborate(self, platform):
        m = Module()
        plan = self._plan
        e_prev = Signal(signed(plan.e.width), name="e_prev")

        # E = YSP - Y
        m.d.comb += self.e.eq(self.ysp - self.y)
        # ED = E - E_prev
        m.d.comb += self.ed.eq(self.e - e_prev)
        # E_prev <= E on a valid sample
        with m.If(self.in_valid):
            m.d.sync += e_prev.eq(self.e)

        if not self._cuts:
            # X0 = sat(rhu(kp_q·ED, N), -2^N, 2^N - 1)
            m.d.comb += self.x0.eq(sat_const_product(m, self.ed, self._x0_plan, "kp_ed"))
            # X1 = sat(rhu(ki_q·E, N), -2^N, 2^N - 1)
            m.d.comb += self.x1.eq(sat_const_product(m, self.e, self._x1_plan, "ki_e"))
            m.d.comb += self.out_valid.eq(self.in_valid)
            return m
        cut = lambda name, d: register_cut(m, name, name in self._cuts, d)
        data = cut("ipm_e", {"valid": self.in_valid, "e": self.e, "ed": self.ed})
        # X0 = sat(rhu(kp_q·ED, N), -2^N, 2^N - 1), X1 = sat(rhu(ki_q·E, N), -2^N, 2^N - 1):
        # the saturation selects from the input, the products as balanced shift-add trees
        gains = {"kp": (data["ed"], self._x0_plan), "ki": (data["e"], self._x1_plan)}
        state = {"valid": data["valid"]}
        finish = {}
        for g, (value, sp) in gains.items():
            terms, finish[g] = _gain_stages(value, sp)
            state.update({f"{g}_t{j}": t for j, t in enumerate(terms)})
            if sp.v_lo is not None:
                state[f"{g}_lo"] = value <= sp.v_lo
            if sp.v_hi is not None:
                state[f"{g}_hi"] = value >= sp.v_hi
        for level in range(1, IPM_TREE_LEVELS + 1):
            nxt = {k: v for k, v in state.items() if "_t" not in k}
            for g in gains:
                terms = [state[k] for k in sorted((k for k in state if k.startswith(f"{g}_t")),
                                                  key=lambda k: int(k.split("_t")[1]))]
                # one level of the tree: pairwise sums
                summed = [terms[j] + terms[j + 1] for j in range(0, len(terms) - 1, 2)]
                if len(terms) % 2:
                    summed.append(terms[-1])
                nxt.update({f"{g}_t{j}": t for j, t in enumerate(summed)})
            state = cut(f"ipm_m{level}", nxt)
        out = {k: v for k, v in state.items() if "_t" not in k}
        for g in gains:
            # rhu(k·v, s) on the band
            out[f"{g}_mid"] = finish[g](state[f"{g}_t0"])
        state = cut("ipm_p", out)
        xs = []
        for g, (value, sp) in gains.items():
            result = state[f"{g}_mid"]
            if sp.v_lo is not None:
                result = Mux(state[f"{g}_lo"], sp.lo, result)
            if sp.v_hi is not None:
                result = Mux(state[f"{g}_hi"], sp.hi, result)
            xs.append(result)
        m.d.comb += [self.x0.eq(xs[0]), self.x1.eq(xs[1]), self.out_valid.eq(state["valid"])]
        return m
