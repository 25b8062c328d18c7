"""Integration module (IM, paper §4.3): the saturating accumulator at the controller's output."""

from __future__ import annotations

from amaranth.hdl import Module, Mux, Signal
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from golden.plan import IMPlan

__all__ = ["IM"]


class IM(wiring.Component):
    """Integration module: accumulate the TS-FIM output and clamp it to the actuator limits.

    Per valid sample (paper §4.3, SPEC §2)::

        V = VD + R_prev                     [v]     (plan.im.v)
        R = sat(V, vmin_q, vmax_q)          [sG.N]  (plan.im.r)

    ``R_prev`` is the output register itself: it loads R on a clock with ``in_valid = 1``, holds
    otherwise (``r`` keeps the last command between valid results) and resets to 0. The
    accumulator holds the saturated value, so it leaves a limit as soon as VD changes sign.

    Latency 1: the R of a sample presented in cycle n is on ``r`` in cycle n + 1, with
    ``out_valid = 1`` for that one cycle.

    Cost: one adder of V bits, two comparisons with constants, G + 1 register bits.

    Parameters
    ----------
    plan : IMPlan
        Widths and limits (``make_plan(spec).im``).

    Attributes
    ----------
    in_valid : In(1)
    vd : In(signed(N + 1))
        TS-FIM output, [sV.N].
    out_valid : Out(1)
    r : Out(signed(G))
        Actuator command, [sG.N].
    """

    def __init__(self, *, plan):
        if not isinstance(plan, IMPlan):
            raise TypeError(f"plan must be an IMPlan (make_plan(spec).im), not {plan!r}")
        self._plan = plan
        super().__init__({
            "in_valid": In(1),
            "vd": In(plan.vd.shape()),
            "out_valid": Out(1),
            "r": Out(plan.r.shape()),
        })

    @property
    def plan(self):
        """The :class:`~golden.plan.IMPlan`."""
        return self._plan

    @property
    def latency(self):
        """Clock edges from a valid vd to its r: 1."""
        return 1

    def elaborate(self, platform):
        m = Module()
        plan = self._plan
        v = Signal(plan.v.shape(), name="v")
        r_next = Signal(plan.r.shape(), name="r_next")

        # V = VD + R_prev
        m.d.comb += v.eq(self.vd + self.r)
        # R = sat(V, vmin_q, vmax_q)
        m.d.comb += r_next.eq(Mux(v > plan.vmax_q, plan.vmax_q,
                                  Mux(v < plan.vmin_q, plan.vmin_q, v)))
        # R_prev <= R on a valid sample; out_valid marks the cycle a new R appears
        with m.If(self.in_valid):
            m.d.sync += self.r.eq(r_next)
        m.d.sync += self.out_valid.eq(self.in_valid)
        return m
