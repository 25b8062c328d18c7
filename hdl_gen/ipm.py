"""Input processing module (IPM, paper §4.1): error, error difference and the two gains.

The gains Kp and Ki are constants of the generated hardware, so their products are built as
shift-and-add networks from the canonical signed-digit (CSD) form of the constant, and the
saturation to [sV.N] is decided by two comparisons with constants before the multiply: only the
narrow band of inputs whose product does not saturate goes through the adders. No multiplier
(DSP block) is spent on either gain.
"""

from __future__ import annotations

from amaranth.hdl import Const, Module, Mux, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from golden.plan import IPMPlan, SatConstProduct

from .constmul import adder_count, const_mul, rhu
from .pipeline import check_stages, register_cut
from .variants import latency

__all__ = ["IPM_CUTS", "SatConstProduct", "sat_const_product", "IPM"]


def _adders(plan: SatConstProduct) -> int:
    """Adders/subtractors of the shift-add network: CSD digits of k minus one, or 0."""
    return adder_count(plan.k) if plan.needs_product else 0


def sat_const_product(m, value, plan, name, cut=None):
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
    cut : callable or None
        ``cut(data) -> data``: a register cut (:func:`hdl_gen.pipeline.register_cut`) applied
        between the product and the saturation; None (default) for none.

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
    if cut is not None:
        # register cut between the product and the saturation: the product and the selections
        parts = cut({f"{name}_mid": mid if not isinstance(mid, int) else Const(0, 1),
                     **({f"{name}_lo": sel_lo} if sel_lo is not None else {}),
                     **({f"{name}_hi": sel_hi} if sel_hi is not None else {})})
        mid = parts[f"{name}_mid"] if not isinstance(mid, int) else 0
        sel_lo = parts.get(f"{name}_lo", sel_lo)
        sel_hi = parts.get(f"{name}_hi", sel_hi)
    result = mid
    if sel_lo is not None:
        result = Mux(sel_lo, plan.lo, result)
    if sel_hi is not None:
        result = Mux(sel_hi, plan.hi, result)
    return result


#: Register cut points of the IPM, in order: after E and ED, after the gain products.
IPM_CUTS = ("ipm_e", "ipm_p")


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
    (:data:`IPM_CUTS`) register E, ED (``ipm_e``) and the gain products before their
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
        self._x0_plan = plan.x0_gain
        self._x1_plan = plan.x1_gain
        super().__init__({
            "in_valid": In(1),
            "ysp": In(plan.y.shape()),
            "y": In(plan.y.shape()),
            "out_valid": Out(1),
            "x0": Out(plan.x.shape()),
            "x1": Out(plan.x.shape()),
            "e": Out(plan.e.shape()),
            "ed": Out(plan.ed.shape()),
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
        """:class:`~golden.plan.SatConstProduct` of the Kp gain (``plan.x0_gain``)."""
        return self._x0_plan

    @property
    def x1_plan(self):
        """:class:`~golden.plan.SatConstProduct` of the Ki gain (``plan.x1_gain``)."""
        return self._x1_plan

    @property
    def kp_adders(self):
        """Adders of the Kp shift-add network (CSD digits of kp_q minus one, or 0)."""
        return _adders(self._x0_plan)

    @property
    def ki_adders(self):
        """Adders of the Ki shift-add network."""
        return _adders(self._x1_plan)

    def elaborate(self, platform):
        m = Module()
        plan = self._plan
        e_prev = Signal(plan.e.shape(), name="e_prev")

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
        data = register_cut(m, "ipm_e", "ipm_e" in self._cuts,
                            {"valid": self.in_valid, "e": self.e, "ed": self.ed})
        valid = [data["valid"]]

        def cut(parts):
            out = register_cut(m, "ipm_p", "ipm_p" in self._cuts, {"valid": valid[0], **parts})
            valid[0] = out.pop("valid")
            return out

        # X0 = sat(rhu(kp_q·ED, N), -2^N, 2^N - 1), X1 = sat(rhu(ki_q·E, N), -2^N, 2^N - 1)
        x0 = sat_const_product(m, data["ed"], self._x0_plan, "kp_ed", cut=cut)
        v0 = valid[0]
        valid[0] = data["valid"]
        x1 = sat_const_product(m, data["e"], self._x1_plan, "ki_e", cut=cut)
        m.d.comb += [self.x0.eq(x0), self.x1.eq(x1), self.out_valid.eq(v0)]
        return m
