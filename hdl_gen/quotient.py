"""The quotient of the OFM (paper §4.2.3): ``VD = NUM / DEN`` in the output format, ``VD = 0``
when ``DEN = 0``.

The OFM ends with the division of the numerator ``A = Σ a_g`` (``plan.num``, N + zf fractional
bits) by the denominator ``B = Σ O_g`` (``plan.den``, N fractional bits), rounded to ``[sV.N]``.
This module holds that tail once, so every design that forms a weighted average reuses it:

- ``divider="binary32"`` (the paper's path): ``VD = F2FP(FDiv(FP2F(A), FP2F(B)))``;
- ``divider="fixed"``: the correctly rounded quotient ``VD = sat(rhu(A·2^N / (B·2^zf)))`` by a
  non-restoring integer divider, no binary32 (``docs/numerics.md``, "The quotient").

The datapath is written by :class:`QuotientPath`, which adds its logic and its register cuts to a
caller's module (the OFM inlines it, so its Verilog has no extra level of hierarchy);
:class:`Quotient` wraps the same path as a component of its own.
"""

from __future__ import annotations

from fractions import Fraction

from amaranth.hdl import Cat, Const, Module, Mux, Signal, signed, unsigned
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from .carry import AddSub, fused
from .float32 import F2FP, FDiv, FP2F
from .pipeline import check_reset, check_stages, register_cut
from .variants import latency

__all__ = ["DIVIDERS", "QUOTIENT_CUTS", "PLAN_ATTRIBUTES", "QuotientPath", "Quotient", "quotient_cuts",
           "fixed_steps", "fp2f_levels", "quotient_segments"]

#: Dividers of the quotient, the paper's first (the golden model's ``golden.quotient.DIVIDERS``).
DIVIDERS = ("binary32", "fixed")

#: The coarse register cut points of the quotient, in pipeline order, for both dividers:
#: ``fp2f`` after the operand conversion (binary32: the two FP2F; fixed: magnitude and
#: rounding bias), ``div`` after the division (the output conversion is the last segment).
QUOTIENT_CUTS = ("fp2f", "div")


def fixed_steps(plan) -> int:
    """Quotient bits K of the fixed divider: enough for ``rhu(max |Z|·2^(N−zf))``.

    ``|A| <= max_g |Z_g|·B`` (the weights O_g are >= 0), so the rounded quotient magnitude is
    at most ``floor(max |Z|·2^(N−zf) + 1/2)``.
    """
    zmax = max(max(-r.z_min, r.z_max) for r in plan.rules)
    bound = Fraction(zmax) * Fraction(2) ** (plan.n - plan.zf) + Fraction(1, 2)
    return max(1, int(bound).bit_length())


def quotient_cuts(plan, divider="binary32", *, steps=None, levels=None) -> tuple:
    """Every register cut point of the quotient of ``divider``, in pipeline order.

    binary32: ``fp2f_a`` (after the FP2F magnitudes), ``fp2f_z<k>`` (after the zero test of the
    normaliser level that shifts by 2**k), ``fp2f_l<k>`` (after that level; k from the
    numerator's top level down to 0), ``fp2f_g`` (after the rounding decision, before the
    31-bit increment), ``fp2f``, ``d1`` .. ``d26``
    (after step j of :class:`FDiv`; ``d26`` is before its rounding), ``d27`` (after its
    normalisation and rounding decision, :data:`FDiv.NORM`), ``div``, ``f2fp_t`` (after the F2FP
    exponent distance), ``f2fp_h<k>`` (after its shifter's level k, every level but the last),
    ``f2fp_s`` (after the alignment shifter), ``f2fp_r`` (after its rounding). fixed: ``fp2f_c`` (the
    operand and rounding bias adder split in two: after its low half and carry), ``fp2f``
    (after the operand and rounding bias), ``d1`` .. ``d<K−1>`` (after step j of the K-step divider),
    ``div`` (after step K), ``sign`` (after −q and the saturation comparisons, before the
    multiplexers of the sign). ``steps`` (fixed only) sets K, at least :func:`fixed_steps`, and
    ``levels`` (binary32 only) the normaliser levels L of the cut names, at least
    :func:`fp2f_levels` (a design with several quotients gives them one K or one L, so their
    cuts line up; a level a numerator does not have is a register before its first,
    :class:`hdl_gen.float32.FP2F`).
    """
    _check_divider(divider)
    if divider == "binary32":
        steps = tuple(f"d{j}" for j in range(1, FDiv.NORM + 2))
        levels = tuple(c for k in reversed(range(_check_levels(plan, levels)))
                       for c in (f"fp2f_z{k}", f"fp2f_l{k}"))
        return (("fp2f_a",) + levels + ("fp2f_g", "fp2f") + steps + ("div",)
                + tuple(_F2FP_CUT[c] for c in F2FP.cuts_of(plan.n)))
    k = _check_steps(plan, steps)
    return ("fp2f_c", "fp2f") + tuple(f"d{j}" for j in range(1, k)) + ("div", "sign")


#: The quotient's names of the F2FP unit's cuts (:meth:`hdl_gen.float32.F2FP.cuts_of`).
_F2FP_CUT = {"dist": "f2fp_t", "shift": "f2fp_s", "round": "f2fp_r",
             **{f"level{k}": f"f2fp_h{k}" for k in range(len(F2FP.CUTS))}}


def fp2f_levels(plan) -> int:
    """Normaliser levels of the numerator's FP2F: ``ceil(log2(width))`` (the shifts by 2^k,
    k = L − 1 .. 0)."""
    return (plan.num.width - 1).bit_length()


def _check_levels(plan, levels) -> int:
    need = fp2f_levels(plan)
    if levels is None:
        return need
    top = FP2F.LEVELS
    if isinstance(levels, bool) or not isinstance(levels, int) or not need <= levels <= top:
        raise ValueError(f"levels must be an integer in [{need}, {top}] (the numerator needs "
                         f"{need}), not {levels!r}")
    return levels


def quotient_segments(plan, divider, d, *, steps=None, target=None) -> dict:
    """``{cut: ns}``: the estimated delay of the quotient's logic closed by each of its cuts
    (:func:`quotient_cuts`) and by the output register ``out`` after it, on the delay model
    ``d`` (:class:`hdl_gen.timing.DelayModel`); ``steps`` as :func:`quotient_cuts`; ``target``
    as :class:`QuotientPath`'s."""
    from .timing import log4

    n = plan.n
    wn, wden = plan.num.width, plan.den.width
    seg = {}
    if divider == "binary32":
        # FP2F with cuts (the forms of a cut unit, hdl_gen.float32.FP2F; a unit without any,
        # at a low clock, has a LUT level more after |A| and after its packing adder): |A| (one
        # adder, value = 0 beside it) and the normaliser; sticky, RNE increment, pack
        seg["fp2f_a"] = d.add(wn)
        for k in reversed(range(fp2f_levels(plan))):
            # zero detect of the top 2^k bits (cut fp2f_z<k>), then the multiplexer
            seg[f"fp2f_z{k}"] = d.lut(log4(1 << k))
            seg[f"fp2f_l{k}"] = d.lut()
        # the sticky OR and the RNE decision (cut fp2f_g), then the 31-bit increment and pack
        seg["fp2f_g"] = d.lut(log4(wn)) + d.lut()
        seg["fp2f"] = d.add(31)
        for j in range(1, 27):
            # a step with cuts (non-restoring): its operand's XOR LUT, one adder
            seg[f"d{j}"] = d.lut() + d.add(26)
        # the normalisation and rounding decision (d27, FDiv.NORM), then the packing adder;
        # without the cut d27 the zero selection after the adder
        seg["d27"] = d.lut(2) + d.lut()
        seg["div"] = d.add(31)
        # F2FP: the exponent distance (t and, beside it, the saturation tests), then per
        # shifter level its sticky bit, the OR of the 2^k bits it drops, t[k] and the last
        # sticky bit (its multiplexer, one LUT level, is beside it)
        seg["f2fp_t"] = d.add(8)
        levels = n.bit_length()
        for k in range(levels):
            seg["f2fp_s" if k == levels - 1 else f"f2fp_h{k}"] = d.lut(log4((1 << k) + 2))
        # the cut F2FP rounds and applies the sign in one adder; then only multiplexers
        seg["f2fp_r"] = d.add(n + 2)
        seg["out"] = d.lut(3)
    else:
        # the bias adder: its low half and carry (fp2f_c, with the operand's inversion), the
        # high half; without the cut both in one stage
        low, split, top = _bias_split(plan)
        seg["fp2f_c"] = d.lut() + d.add(split - low)
        seg["fp2f"] = d.add(top - split + 1)
        k = _check_steps(plan, steps)
        # a non-restoring step: the add/subtract choice (a LUT per operand bit: Yosys does not
        # fold it into the carry chain's own LUTs; on a target of hdl_gen.carry the chain's
        # LUTs take it), one adder
        step = d.add(wden + 3) + (0 if fused(target) else d.lut())
        for j in range(1, k):
            seg[f"d{j}"] = step
        seg["div"] = step
        # −q and the comparisons with the limits side by side, the saturation multiplexers
        seg["sign"] = d.add(n + 2) + d.lut()
        # the sign, DEN = 0 and out_valid multiplexers
        seg["out"] = d.lut(3)
    return seg


def _bias_split(plan) -> tuple:
    """``(low, split, top)`` of the fixed divider's bias adder: its carry chain starts at bit
    ``low`` (below, one addend is 0), the cut ``fp2f_c`` splits it at bit ``split``, its
    operands have ``top`` bits."""
    s = plan.n - plan.zf
    up, down = max(0, s), max(0, -s)
    top = max(plan.num.width + up + 1, plan.den.width + down)
    low = max(up + 1, down)
    return low, (low + top) // 2, top


def _nonrestoring_steps(m, data, cut, k, w, target=None) -> dict:
    """The K steps of the fixed divider on ``data`` (``x`` = X', ``den`` = B, W = ``w`` its
    width; cuts ``d1`` .. ``d{K−1}``, ``div``): the data of the last cut, P's K signs under
    ``sgn`` (bit i: 1 − q_i). Each step's adder is an :class:`hdl_gen.carry.AddSub` for
    ``target``."""
    # non-restoring steps, quotient bit of weight 2^i at step K − i. P, the partial
    # remainder, is R − q_{i+1}'·B·2^(i+1) with q' = 1 − q: the restoring remainder R, or R
    # less the B·2^(i+1) the restoring divider would have added back. Each step is one
    # adder whose operation the last quotient bit selects: P ± B·2^i on the window of P
    # above bit i, the new P equals the restoring R − B·2^i and q_i is its sign (so the
    # quotient bits are the restoring divider's); no multiplexer after the adder.
    rem = data["x"]
    signs = []
    for j in range(1, k + 1):
        i = k - j
        d = data["den"]
        # the window: unsigned at the first step (P = X' >= 0), else signed, in (−2B, 2B)
        window = Cat(rem[i:], Const(0, 1)).as_signed() if j == 1 else rem[i:].as_signed()
        # add B when the last P was negative (q_{i+1} = 0), else subtract it: P + (B ^ m)
        # + m with m = q_{i+1}, the carry in as a low bit of both operands
        # (the bits are kept as P's signs, s = 1 − q: no inverter after the carry chain)
        sub = Const(1, 1) if j == 1 else ~signs[0]
        if j == 1 or not fused(target):
            bp = Cat(d, Const(0, 2)).as_signed()
            op = Signal(signed(w + 2), name=f"q_op{j}")
            m.d.comb += op.eq(Mux(sub, ~bp, bp))
            wide = Signal(signed(w + 4), name=f"q_sum{j}")
            m.d.comb += wide.eq(Cat(Const(1, 1), window).as_signed() + Cat(sub, op).as_signed())
        else:
            # the same sum, its bits 0 .. W + 2, as A + (B ^ sub): A = 1 and the window
            # (W + 2 bits), B = 0, B (the divisor), 0, 0
            step = m.submodules[f"q_step{j}"] = AddSub(width=w + 3, target=target)
            m.d.comb += [step.a.eq(Cat(Const(1, 1), window)),
                         step.b.eq(Cat(Const(0, 1), d, Const(0, 2))), step.sub.eq(sub)]
            wide = Signal(w + 3, name=f"q_sum{j}")
            m.d.comb += wide.eq(step.s)
        diff = wide[1:]
        # the new P in (−B·2^i, B·2^i): its window above bit i in W + 1 bits, signed
        nrem = Signal(i + w + 1, name=f"q_rem{j}")
        m.d.comb += nrem.eq(Cat(rem[:i], diff[:w + 1]))
        signs.insert(0, diff[w + 1])
        sv = Signal(len(signs), name=f"q_sgn{j}")
        m.d.comb += sv.eq(Cat(*signs))
        name = "div" if j == k else f"d{j}"
        data = cut(name, {"valid": data["valid"], "rem": nrem, "sgn": sv, "den": d,
                          "neg": data["neg"], "den_zero": data["den_zero"]})
        rem = data["rem"]
        signs = [data["sgn"][b] for b in range(len(signs))]
    return data


def _check_steps(plan, steps) -> int:
    need = fixed_steps(plan)
    if steps is None:
        return need
    if isinstance(steps, bool) or not isinstance(steps, int) or not need <= steps <= 256:
        raise ValueError(f"steps must be an integer in [{need}, 256] (the quotient needs "
                         f"{need} bits), not {steps!r}")
    return steps


#: What the quotient reads of a plan (the quotient plan of one output of a general system,
#: ``hdl_gen.general_view._quotient_plan``, or any object with these attributes): N, zf, the
#: formats of the dividend, the divisor and the quotient, and the rules' consequent ranges
#: ``z_min``, ``z_max``.
PLAN_ATTRIBUTES = ("n", "zf", "num", "den", "rules", "vd")


def _check_plan(plan):
    if not all(hasattr(plan, a) for a in PLAN_ATTRIBUTES):
        raise TypeError(f"plan must have the attributes {', '.join(PLAN_ATTRIBUTES)} (the "
                        f"quotient plan of one output), not {plan!r}")
    return plan


def _check_divider(divider):
    if divider not in DIVIDERS:
        raise ValueError(f"divider must be one of {', '.join(map(repr, DIVIDERS))}, "
                         f"not {divider!r}")
    return divider


class QuotientPath:
    """The quotient datapath, added to a caller's module by :meth:`build`.

    Creates the probe signals ``a_f32``, ``b_f32``, ``q_f32`` and ``den_zero`` (binary32) when
    constructed, so a component that inlines the path can expose them as its own.

    Parameters
    ----------
    plan : quotient plan (:data:`PLAN_ATTRIBUTES`)
    divider : str
        One of :data:`DIVIDERS`.
    stages : tuple of str
        Enabled register cuts, an ordered subset of :func:`quotient_cuts`.
    steps : int or None
        fixed only: quotient bits K (default :func:`fixed_steps`).
    levels : int or None
        binary32 only: the FP2F levels L of the cut names (default :func:`fp2f_levels`).
    reset : str
        ``"all"`` (default) or ``"control"``: the data registers carry no reset
        (:data:`hdl_gen.pipeline.RESETS`).
    target : str or None
        fixed only: the device the design is placed for; on a target of
        :data:`hdl_gen.carry.TARGETS` each step's add/subtract choice is in the carry chain's
        own LUTs (:class:`hdl_gen.carry.AddSub`). None (default): plain RTL.
    """

    def __init__(self, *, plan, divider="binary32", stages=(), steps=None, levels=None,
                 reset="all", target=None):
        self.reset = check_reset(reset)
        self.target = target
        self.plan = _check_plan(plan)
        self.divider = _check_divider(divider)
        if steps is not None and divider != "fixed":
            raise ValueError("steps applies to the fixed divider only")
        if levels is not None and divider != "binary32":
            raise ValueError("levels applies to the binary32 divider only")
        self.steps = _check_steps(self.plan, steps) if divider == "fixed" else None
        self.cuts = quotient_cuts(self.plan, divider, steps=self.steps, levels=levels)
        self.stages = check_stages(stages, self.cuts)
        self.a_f32 = Signal(32, name="a_f32")
        self.b_f32 = Signal(32, name="b_f32")
        self.q_f32 = Signal(32, name="q_f32")
        self.den_zero = Signal(name="den_zero")

    @property
    def latency(self) -> int:
        """Clock cycles from ``num``/``den`` to ``vd``: one per enabled cut."""
        return latency(self.stages)

    def build(self, m, valid, num, den, zero=0):
        """Add the path to ``m``; return ``(valid, vd)`` at its end (vd = ``zero`` when den = 0,
        ``zero`` an integer constant in the output format: 0 for the paper's machine, a general
        output's MID)."""
        vd_q = getattr(self.plan, "vd", None)
        if isinstance(zero, bool) or not isinstance(zero, int) or \
                (vd_q is not None and not vd_q.min_int <= zero <= vd_q.max_int):
            raise ValueError(f"zero must be an integer in the output format, not {zero!r}")
        if self.divider == "fixed":
            return self._build_fixed(m, valid, num, den, zero)
        plan = self.plan
        cut = lambda name, data: register_cut(m, name, name in self.stages, data,
                                              reset=self.reset)
        steps = [int(c[1:]) - 1 for c in self.stages if c.startswith("d") and c != "div"]

        # FP2F: ã = fl32(A·2^-(N+zf)), b̃ = fl32(B·2^-N); den_zero = (B = 0)
        norm = tuple("abs" if c == "fp2f_a" else c[5:] for c in self.stages
                     if c.startswith("fp2f_"))
        m.submodules.fp2f_a = fp2f_a = FP2F(width=plan.num.width, frac_bits=plan.num.frac_bits,
                                            cuts=norm, reset=self.reset)
        m.submodules.fp2f_b = fp2f_b = FP2F(width=plan.den.width + 1,
                                            frac_bits=plan.den.frac_bits, cuts=norm,
                                            reset=self.reset)
        m.d.comb += [fp2f_a.value.eq(num), fp2f_b.value.eq(den),
                     self.a_f32.eq(fp2f_a.result), self.b_f32.eq(fp2f_b.result),
                     self.den_zero.eq(~den.any())]
        # the side signals travel with the normalisers' registers
        data = {"valid": valid, "den_zero": self.den_zero}
        for c in self.cuts:
            if c.startswith("fp2f_"):
                data = cut(c, data)
        data = cut("fp2f", {"valid": data["valid"], "a_f32": self.a_f32, "b_f32": self.b_f32,
                            "den_zero": data["den_zero"]})

        # FDiv: q = fl32(ã / b̃), with its own registers after the chosen steps
        m.submodules.fdiv = fdiv = FDiv(cuts=steps, reset=self.reset)
        m.d.comb += [fdiv.a.eq(data["a_f32"]), fdiv.b.eq(data["b_f32"]),
                     self.q_f32.eq(fdiv.q)]
        for i in steps:
            # the side signals travel with the divider's registers
            data = cut(f"d{i + 1}", {"valid": data["valid"], "den_zero": data["den_zero"]})
        data = cut("div", {"valid": data["valid"], "q_f32": self.q_f32,
                           "den_zero": data["den_zero"]})

        # F2FP: VD = sat(floor(q·2^N + 1/2), −2^N, 2^N − 1); VD = zero (0) if B = 0
        units = F2FP.cuts_of(plan.n)
        shift = tuple(c for c in units if _F2FP_CUT[c] in self.stages)
        m.submodules.f2fp = f2fp = F2FP(n=plan.n, cuts=shift, reset=self.reset)
        m.d.comb += f2fp.f.eq(data["q_f32"])
        for c in units:
            # the side signals travel with the unit's registers
            data = cut(_F2FP_CUT[c], {"valid": data["valid"], "den_zero": data["den_zero"]})
        return data["valid"], Mux(data["den_zero"], zero, f2fp.value)

    def _build_fixed(self, m, valid, num, den, zero=0):
        """The fixed divider: ``VD = sat(rhu(A·2^N / (B·2^zf)))``, non-restoring, K steps.

        With ``neg = A < 0`` and ``s = N − zf`` the rounded magnitude is the floor quotient
        ``floor(X / (2·B·2^max(0, −s)))``,
        ``X = 2·|A|·2^max(0, s) + B·2^max(0, −s) − neg``
        (round half up on the signed value is half up on |A| for A >= 0 and half down for
        A < 0). The power-of-two factor of the divisor drops the same low bits of X, so the
        divider divides ``X' = X >> t`` (t = 1 + max(0, −s)) by B itself.
        """
        plan = self.plan
        n, s = plan.n, plan.n - plan.zf
        cut = lambda name, data: register_cut(m, name, name in self.stages, data,
                                              reset=self.reset)
        k = self.steps
        w = plan.den.width

        # operands: neg = (A < 0), den_zero = (B = 0), X' = (2|A|·2^s+ + B·2^s- − neg) >> t;
        # for A < 0, 2|A|·2^s+ − 1 = ~(2A·2^s+), so X is one adder on A or its complement
        neg = Signal(name="q_neg")
        m.d.comb += [neg.eq(num[-1]), self.den_zero.eq(~den.any())]
        up, down = max(0, s), max(0, -s)
        t = 1 + down
        a2 = Signal(signed(plan.num.width + up + 1), name="q_a2")
        m.d.comb += a2.eq(num << (up + 1))
        x = Signal(w + k, name="q_x")
        # X' = floor((|A|·2^(s+ + 1) + B·2^s- − neg) / 2^t): the rounding bias folded in
        if "fp2f_c" in self.stages:
            # the adder in two halves: the low one and its carry, then the high one
            _, split, _ = _bias_split(plan)
            ea, eb = Mux(neg, ~a2, a2).as_unsigned(), (den << down).as_unsigned()
            lo = Signal(split + 1, name="q_bias_lo")
            m.d.comb += lo.eq(ea[:split] + eb[:split])
            part = cut("fp2f_c", {"valid": valid, "lo": lo, "a_hi": ea[split:],
                                  "b_hi": eb[split:] if len(eb) > split else Const(0, 1),
                                  "den": den, "neg": neg, "den_zero": self.den_zero})
            valid, den, neg = part["valid"], part["den"], part["neg"]
            den_zero = part["den_zero"]
            hi = part["a_hi"] + part["b_hi"] + part["lo"][split]
            biased = Cat(part["lo"][:split], hi)
        else:
            biased = Mux(neg, ~a2, a2).as_unsigned() + (den << down)
            den_zero = self.den_zero
        m.d.comb += x.eq(biased[t:t + w + k])
        data = cut("fp2f", {"valid": valid, "x": x, "den": den, "neg": neg,
                            "den_zero": den_zero})

        data = _nonrestoring_steps(m, data, cut, k, w, self.target)

        # sign and saturation: VD = neg ? −min(q, 2^N) : min(q, 2^N − 1); VD = 0 if B = 0
        # (−q is formed beside the comparisons, not after them), on the signs S = 2^K − 1 − q:
        # q > L is S < 2^K − 1 − L, and −q = S_low + 1 − 2^b on the low b = min(K, N + 1) bits
        sg = data["sgn"]
        lim_p, lim_n = (1 << n) - 1, 1 << n
        full = (1 << k) - 1
        low = sg[:n + 1]
        q_low = Signal(n + 1, name="q_low")
        m.d.comb += q_low.eq(~low)
        # (with K <= N quotient bits no saturation can happen: the comparisons are left out)
        pos = Mux(sg < full - lim_p, Const(lim_p, n + 1), q_low) if k > n else q_low
        minus_q = Signal(signed(n + 2), name="q_minus")
        m.d.comb += minus_q.eq(low + (1 - (1 << len(low))))
        negv = Mux(sg < full - lim_n, Const(-lim_n, signed(n + 2)), minus_q) if k > n \
            else minus_q
        data = cut("sign", {"valid": data["valid"], "pos": pos, "negv": negv,
                            "neg": data["neg"], "den_zero": data["den_zero"]})
        vd = Signal(signed(n + 1), name="q_vd")
        m.d.comb += vd.eq(Mux(data["den_zero"], zero, Mux(data["neg"], data["negv"],
                                                           data["pos"])))
        return data["valid"], vd


class Quotient(wiring.Component):
    """``VD = NUM / DEN`` rounded to ``[sV.N]``, ``VD = 0`` when ``DEN = 0`` (paper §4.2.3).

    ``divider="binary32"``::

        ã = FP2F(NUM, N + zf),  b̃ = FP2F(DEN, N),  q = FDiv(ã, b̃)
        VD = F2FP(q, N) = sat(floor(q·2^N + 1/2), −2^N, 2^N − 1)

    Parameters
    ----------
    plan : quotient plan (:data:`PLAN_ATTRIBUTES`)
        Width plan; ``num`` and ``den`` have the formats ``plan.num`` and ``plan.den``.
    divider : str
        One of :data:`DIVIDERS` (default ``"binary32"``).
    stages : tuple of str
        Register cuts, an ordered subset of :func:`quotient_cuts` (``fp2f``, ``d1``, ...,
        ``div``). Default ``()``.
    reset : str
        ``"all"`` (default) or ``"control"`` (:data:`hdl_gen.pipeline.RESETS`).

    Attributes
    ----------
    in_valid : In(1)
        Valid strobe; travels with the data to ``out_valid``.
    num : In(signed(plan.num.width))
    den : In(unsigned(plan.den.width))
    out_valid : Out(1)
    vd : Out(signed(N + 1))
        Quotient ``[sV.N]`` (not gated by ``out_valid``).

    ``divider="fixed"``::

        VD = sat(rhu(NUM·2^N / (DEN·2^zf)), −2^N, 2^N − 1)      correctly rounded

    by a K-step non-restoring divider (K = :func:`fixed_steps`) of one (W + 3)-bit adder per
    step on the window of the partial remainder, adding or subtracting as the last quotient
    bit says, W = ``plan.den.width``; the rounding is a bias
    added to the dividend before the steps, so the end is only the sign and the saturation.

    Notes
    -----
    Latency ``len(stages)``. Cost: binary32: two FP2F, one FDiv, one F2FP; fixed: one
    ``plan.num.width``-bit negation and bias adder, K subtractors of W + 1 bits with their
    multiplexers, an (N + 2)-bit negation; no multiplier.
    """

    def __init__(self, *, plan, divider="binary32", stages=(), reset="all"):
        self._path = QuotientPath(plan=plan, divider=divider, stages=stages, reset=reset)
        super().__init__({"in_valid": In(1), "num": In(signed(plan.num.width)),
                          "den": In(unsigned(plan.den.width)), "out_valid": Out(1),
                          "vd": Out(signed(plan.vd.width))})

    @property
    def plan(self):
        return self._path.plan

    @property
    def divider(self) -> str:
        return self._path.divider

    @property
    def stages(self) -> tuple:
        return self._path.stages

    @property
    def latency(self) -> int:
        """Clock cycles from the inputs to ``vd``: ``len(stages)``."""
        return self._path.latency

    def elaborate(self, platform):
        m = Module()
        valid, vd = self._path.build(m, self.in_valid, self.num, self.den)
        m.d.comb += [self.vd.eq(vd), self.out_valid.eq(valid)]
        return m
