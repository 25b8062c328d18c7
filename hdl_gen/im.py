"""Integration module (IM, paper §4.3): the saturating accumulator at the controller's output."""

from __future__ import annotations

from amaranth.hdl import Const, Module, Mux, Signal, signed
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from golden.plan import IMPlan

__all__ = ["IM", "STATES", "LIMITS", "im_delay"]

#: Where the accumulator R_prev is kept: the output register itself, or outside (a port).
STATES = ("register", "port")
#: Where the saturation limits come from: the plan's constants, or input ports.
LIMITS = ("const", "port")


def im_delay(cplan, target, parallel: bool = True) -> float:
    """Estimated delay of the IM's one-cycle loop R = sat(VD + R, vmin, vmax), register
    included, on ``target`` (:mod:`hdl_gen.timing`): the parallel form of a deep pipeline
    (default), or the paper's (``parallel=False``: the limits are ports, a retunable core's
    fields)."""
    from .timing import model

    d = model(target)
    g = cplan.im.v.width
    if not parallel:
        # V = U + R_prev, then its comparisons with the limits, then the multiplexers
        return d.add(g) + d.add(g + 1) + d.lut(2) + d.reg_ns
    # the parallel IM of a deep pipeline: three adders side by side, then the multiplexers
    return d.add(g + 2) + d.lut(2) + d.reg_ns


class IM(wiring.Component):
    """Integration module: accumulate the TS-FIM output and clamp it to the actuator limits.

    Per valid sample (paper §4.3, docs/spec.md §2)::

        U = (VD << u_shift) + u_offset      [u]     (plan.im.u; U = VD for the paper's machine)
        V = U + R_prev                      [v]     (plan.im.v)
        R = sat(V, vmin_q, vmax_q)          [sG.Fr] (plan.im.r; Fr = N for the paper's)

    ``U`` is a general system's output in physical units on r's grid (docs/fuzzypi.md, "A
    general system"): a shift and a constant, no multiplier.

    ``R_prev`` is the output register itself: it loads R on a clock with ``in_valid = 1``, holds
    otherwise (``r`` keeps the last command between valid results) and resets to 0. The
    accumulator holds the saturated value, so it leaves a limit as soon as VD changes sign.

    Latency 1: the R of a sample presented in cycle n is on ``r`` in cycle n + 1, with
    ``out_valid = 1`` for that one cycle.

    Cost: one adder of V bits, two comparisons with constants, G + 1 register bits.

    The accumulator is a one-cycle loop that no register cut can split. ``parallel=True``
    shortens it for a deep pipeline: beside ``R_prev`` two more registers hold
    ``R_prev − vmax − 1`` and ``R_prev − vmin``, so ``V``, ``V > vmax`` and ``V < vmin`` are three adders side by side
    (``VD + R_prev``, ``VD + (R_prev − vmax − 1) >= 0``, ``VD + (R_prev − vmin) < 0``) followed
    by the multiplexers, instead of an adder followed by two comparisons. Same arithmetic; cost
    two more adders and 2·V register bits. With ``limits="port"`` the limits may change from
    one sample to the next, so the parallel form folds them into U instead: an input register
    holds U, U − vmax − 1 and U − vmin (latency 2), and the loop is the same three adders
    with R_prev and the multiplexers.

    Parameters
    ----------
    plan : IMPlan
        Widths and limits (``make_system_plan(system).im``, ``golden.general.plan``).
    parallel : bool
        The loop with the comparisons beside the adder (default False: the paper's form).
    state : str
        ``"register"`` (default): ``R_prev`` is the output register, as described above.
        ``"port"``: ``R_prev`` is read from the input port ``r_prev`` in the cycle a valid
        ``vd`` arrives and the new R is also on the output ``r_next`` in that cycle, to be
        stored by the caller (one accumulator per channel in a memory,
        :class:`hdl_gen.channels.ChannelFuzzyPI`); ``r`` is still the register of the last R.
        Not with ``parallel`` (its two difference registers are state too).
    registered_input : bool
        The parallel form with the limits folded into an input register that holds U,
        U − vmax − 1 and U − vmin (latency 2), as with ``limits="port"``: the loop is
        R_prev's three adders and the multiplexers, and the net from the TS-FIM's output
        register ends at that register, not in the loop (a Fuzzy-PI placed for ECP5,
        :class:`hdl_gen.fuzzypi.FuzzyPI`). The loop's state is then the unsaturated sum
        and two flags, and R is computed from them outside the loop into ``r`` (latency 3,
        :meth:`_elaborate_flagged`): the adders' sums and signs each drive one LUT, not
        the G multiplexers of R. Constant limits only. Cost: 5·(V + 2) + V + G + 8 register
        bits.
    limits : str
        ``"const"`` (default): vmin_q, vmax_q are the plan's constants. ``"port"``: they are
        read from the input ports ``vmin``, ``vmax`` in the cycle a valid ``vd`` arrives (a table of per-channel limits,
        :class:`hdl_gen.channels.ChannelFuzzyPI`, or the limit fields of a retunable core,
        docs/tunable.md); ``plan`` then gives the formats, which must hold every value
        presented there (:func:`golden.general.tunable.pi_core_im`).

    Attributes
    ----------
    in_valid : In(1)
    vd : In(signed(N + 1))
        TS-FIM output, [sV.N].
    out_valid : Out(1)
    r : Out(signed(G))
        Actuator command, [sG.N].
    r_prev : In(signed(G))
        Only with ``state="port"``.
    r_next : Out(signed(G))
        Only with ``state="port"``: ``sat(U + r_prev, vmin, vmax)``, combinational.
    vmin, vmax : In(signed(G))
        Only with ``limits="port"``.
    """

    def __init__(self, *, plan, parallel=False, state="register", limits="const",
                 registered_input=False):
        if not isinstance(plan, IMPlan):
            raise TypeError(f"plan must be an IMPlan (make_system_plan(system).im), not {plan!r}")
        if not isinstance(parallel, bool):
            raise TypeError(f"parallel must be a bool, not {parallel!r}")
        if state not in STATES:
            raise ValueError(f"state must be one of {', '.join(STATES)}, not {state!r}")
        if parallel and state == "port":
            raise ValueError("parallel applies to state \"register\" only (its difference "
                             "registers are state of the one accumulator)")
        if limits not in LIMITS:
            raise ValueError(f"limits must be one of {', '.join(LIMITS)}, not {limits!r}")
        if not isinstance(registered_input, bool):
            raise TypeError(f"registered_input must be a bool, not {registered_input!r}")
        if registered_input and not parallel:
            raise ValueError("registered_input applies to the parallel form only")
        if registered_input and limits == "port":
            raise ValueError("registered_input applies to constant limits (with limit ports "
                             "the parallel form has its input register already)")
        self._registered_input = registered_input or (parallel and limits == "port")
        self._flagged = registered_input
        self._plan = plan
        self._parallel = parallel
        self._state = state
        self._limits = limits
        members = {
            "in_valid": In(1),
            "vd": In(plan.vd.shape()),
            "out_valid": Out(1),
            "r": Out(plan.r.shape()),
        }
        if state == "port":
            members.update(r_prev=In(plan.r.shape()), r_next=Out(plan.r.shape()))
        if limits == "port":
            members.update(vmin=In(plan.r.shape()), vmax=In(plan.r.shape()))
        super().__init__(members)

    @property
    def plan(self):
        """The :class:`~golden.plan.IMPlan`."""
        return self._plan

    @property
    def latency(self):
        """Clock edges from a valid vd to its r: 1 (2 for the parallel form with an input
        register, which holds U, U − vmax − 1 and U − vmin, with limit ports; 3 with
        ``registered_input``, whose ``r`` registers R from the loop's state)."""
        return 1 + self._registered_input + self._flagged

    def _u(self, m):
        """U = (VD << u_shift) + u_offset, the TS-FIM output on r's grid (VD itself for the
        paper's machine: no logic)."""
        plan = self._plan
        if not (plan.u_shift or plan.u_offset):
            return self.vd
        u = Signal(plan.u.shape(), name="u")
        m.d.comb += u.eq((self.vd << plan.u_shift) + plan.u_offset)
        return u

    def _elaborate_folded(self, m):
        """The parallel form with an input register: the limits folded into U, not into
        R_prev. The register takes U, U − vmax − 1 and U − vmin (with limit ports, the limits
        of the sample, read with its vd); the loop is then three adders with R_prev side by
        side and the multiplexers, whatever the limits of the next sample, and the path from
        the TS-FIM's output register ends at the input register."""
        plan = self._plan
        u = self._u(m)
        w = plan.v.width + 2
        valid = Signal(name="im_in_valid")
        # data beside its valid: reset-less in the form placed for ECP5 (constant limits)
        data = {"shape": signed(w), "reset_less": self._limits == "const"}
        u_r = Signal(name="im_u", **data)
        u_hi = Signal(name="im_u_minus_vmax1", **data)
        u_lo = Signal(name="im_u_minus_vmin", **data)
        m.d.sync += [valid.eq(self.in_valid), u_r.eq(u)]
        if self._limits == "port":
            lo = Signal(plan.r.shape(), name="im_vmin")
            hi = Signal(plan.r.shape(), name="im_vmax")
            m.d.sync += [u_hi.eq(u - self.vmax - 1), u_lo.eq(u - self.vmin),
                         lo.eq(self.vmin), hi.eq(self.vmax)]
        else:
            lo = Const(plan.vmin_q, plan.r.shape())
            hi = Const(plan.vmax_q, plan.r.shape())
            m.d.sync += [u_hi.eq(u - (plan.vmax_q + 1)), u_lo.eq(u - plan.vmin_q)]
        v = Signal(signed(plan.v.width), name="v")
        t_hi = Signal(signed(w), name="v_minus_vmax1")
        t_lo = Signal(signed(w), name="v_minus_vmin")
        # V = U + R_prev; V − vmax − 1 and V − vmin, three adders side by side
        m.d.comb += [v.eq(u_r + self.r), t_hi.eq(u_hi + self.r), t_lo.eq(u_lo + self.r)]
        with m.If(valid):
            # R = sat(V, vmin, vmax)
            m.d.sync += self.r.eq(Mux(~t_hi[-1], hi, Mux(t_lo[-1], lo, v)))
        m.d.sync += self.out_valid.eq(valid)
        return m

    def _elaborate_flagged(self, m):
        """The loop placed for ECP5: its state is the unsaturated V_k = R_(k-1) + U_(k-1)
        and two flags, over_k = V_k > vmax and under_k = V_k < vmin, so that
        R_k = sat(V_k) = over_k ? vmax : under_k ? vmin : V_k is computed outside the
        loop. With the input register holding U_k and what it gives with each limit::

            V_(k+1)     = sat_k ? (over_k ? vmax + U_k : vmin + U_k) : V_k + U_k
            over_(k+1)  = sat_k ? (over_k ? U_k > 0 : U_k > vmax − vmin)
                                : V_k + (U_k − vmax − 1) >= 0
            under_(k+1) = sat_k ? (over_k ? U_k < vmin − vmax : U_k < 0)
                                : V_k + (U_k − vmin) < 0

        (sat_k = over_k ∨ under_k, a register too). The three adders of V_k are the loop's
        only logic before one LUT per bit: their sums and signs each drive one multiplexer,
        whose select, sat_k, is a register; the choices beside them (the parenthesised
        terms) are LUTs of registers, off the adders' path. ``r`` registers R_k (latency 3
        from ``vd``)."""
        plan = self._plan
        u = self._u(m)
        w = plan.v.width + 2
        hi_c, lo_c = plan.vmax_q, plan.vmin_q
        # the input register: U_k and what it gives with each limit, data beside its valid
        # (reset-less)
        valid = Signal(name="im_in_valid")
        data = {"shape": signed(w), "reset_less": True}
        u_hi = Signal(name="im_u_minus_vmax1", **data)
        u_lo = Signal(name="im_u_minus_vmin", **data)
        hu = Signal(name="im_vmax_plus_u", **data)
        lu = Signal(name="im_vmin_plus_u", **data)
        u_r = Signal(name="im_u", **data)
        bits = {name: Signal(name=f"im_{name}", reset_less=True)
                for name in ("u_pos", "u_neg", "u_over_span", "u_under_span")}
        m.d.sync += [valid.eq(self.in_valid), u_r.eq(u),
                     u_hi.eq(u - (hi_c + 1)), u_lo.eq(u - lo_c), hu.eq(u + hi_c),
                     lu.eq(u + lo_c),
                     bits["u_pos"].eq(u > 0), bits["u_neg"].eq(u < 0),
                     bits["u_over_span"].eq(u > hi_c - lo_c),
                     bits["u_under_span"].eq(u < lo_c - hi_c)]
        # the loop's state: V_k unsaturated, over_k, under_k and sat_k = over_k ∨ under_k
        v_k = Signal(signed(plan.v.width), name="im_v")
        over = Signal(name="im_over")
        under = Signal(name="im_under")
        sat = Signal(name="im_sat")
        s = Signal(signed(plan.v.width), name="v")
        t_hi = Signal(signed(w), name="v_minus_vmax1")
        t_lo = Signal(signed(w), name="v_minus_vmin")
        # V_k + U_k; V_k + U_k − vmax − 1 and V_k + U_k − vmin, three adders side by side
        m.d.comb += [s.eq(v_k + u_r), t_hi.eq(v_k + u_hi), t_lo.eq(v_k + u_lo)]
        # the choices of a saturated R_k, LUTs of registers only; kept, so that synthesis
        # does not merge them into the LUTs after the adders (a LUT5 there, and its
        # multiplexer's net to the flip-flop, cost 1.2 ns more)
        keep = {"attrs": {"keep": 1}}
        pick_v = Signal(signed(w), name="im_pick_v", **keep)
        pick_over = Signal(name="im_pick_over", **keep)
        pick_under = Signal(name="im_pick_under", **keep)
        pick_sat = Signal(name="im_pick_sat", **keep)
        m.d.comb += [pick_v.eq(Mux(over, hu, lu)),
                     pick_over.eq(Mux(over, bits["u_pos"], bits["u_over_span"])),
                     pick_under.eq(Mux(over, bits["u_under_span"], bits["u_neg"])),
                     pick_sat.eq(pick_over | pick_under)]
        with m.If(valid):
            m.d.sync += [v_k.eq(Mux(sat, pick_v, s)),
                         over.eq(Mux(sat, pick_over, ~t_hi[-1])),
                         under.eq(Mux(sat, pick_under, t_lo[-1])),
                         # sat_(k+1) = over_(k+1) ∨ under_(k+1): one LUT4 after the signs
                         sat.eq(Mux(sat, pick_sat, ~t_hi[-1] | t_lo[-1]))]
        # R_k = sat(V_k), out of the loop, registered
        late = Signal(name="im_late_valid")
        m.d.sync += [self.r.eq(Mux(over, hi_c, Mux(under, lo_c, v_k))),
                     late.eq(valid), self.out_valid.eq(late)]
        return m

    def _elaborate_parallel(self, m):
        plan = self._plan
        vd = self._u(m)
        w = plan.v.width + 2
        hi_c, lo_c = plan.vmax_q + 1, plan.vmin_q
        # R_prev − vmax − 1 and R_prev − vmin, kept beside R_prev (their reset: R_prev = 0)
        rc_hi = Signal(signed(w), name="r_minus_vmax1", init=-hi_c)
        rc_lo = Signal(signed(w), name="r_minus_vmin", init=-lo_c)
        v = Signal(signed(plan.v.width), name="v")
        t_hi = Signal(signed(w), name="v_minus_vmax1")
        t_lo = Signal(signed(w), name="v_minus_vmin")
        # V = VD + R_prev; V − vmax − 1 and V − vmin, three adders side by side
        m.d.comb += [v.eq(vd + self.r), t_hi.eq(vd + rc_hi), t_lo.eq(vd + rc_lo)]
        over, under = ~t_hi[-1], t_lo[-1]
        with m.If(self.in_valid):
            # R = sat(V, vmin, vmax), and the two differences of the new R
            with m.If(over):
                m.d.sync += [self.r.eq(plan.vmax_q), rc_hi.eq(-1), rc_lo.eq(plan.vmax_q - lo_c)]
            with m.Elif(under):
                m.d.sync += [self.r.eq(plan.vmin_q), rc_hi.eq(plan.vmin_q - hi_c),
                             rc_lo.eq(0)]
            with m.Else():
                m.d.sync += [self.r.eq(v), rc_hi.eq(t_hi), rc_lo.eq(t_lo)]
        m.d.sync += self.out_valid.eq(self.in_valid)
        return m

    def elaborate(self, platform):
        m = Module()
        plan = self._plan
        if self._parallel:
            if self._flagged:
                return self._elaborate_flagged(m)
            if self._registered_input:
                return self._elaborate_folded(m)
            return self._elaborate_parallel(m)
        v = Signal(plan.v.shape(), name="v")
        port = self._state == "port"
        r_next = self.r_next if port else Signal(plan.r.shape(), name="r_next")

        # V = U + R_prev (U = VD for the paper's machine)
        m.d.comb += v.eq(self._u(m) + (self.r_prev if port else self.r))
        # R = sat(V, vmin_q, vmax_q): the plan's constants, or the channel's from the ports
        if self._limits == "port":
            lo, hi = self.vmin, self.vmax
        else:
            lo, hi = plan.vmin_q, plan.vmax_q
        m.d.comb += r_next.eq(Mux(v > hi, hi, Mux(v < lo, lo, v)))
        # R_prev <= R on a valid sample; out_valid marks the cycle a new R appears
        with m.If(self.in_valid):
            m.d.sync += self.r.eq(r_next)
        m.d.sync += self.out_valid.eq(self.in_valid)
        return m
