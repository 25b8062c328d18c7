"""IEEE-754 binary32 units of the TS-FIM output stage (paper §4.2.3).

The output function OFM divides a fixed-point numerator by a fixed-point denominator the way the
paper does it: both are converted to binary32 (:class:`FP2F`), divided in binary32 with
round-to-nearest-even (:class:`FDiv`) and converted back to the fixed-point output format
(:class:`F2FP`). Each unit works on binary32 bit patterns (sign, 8-bit biased exponent, 23-bit
fraction), so it can be verified alone against numpy's ``float32``. The arithmetic contract is
``docs/numerics.md`` ("FP2F, the binary32 division and F2FP").

All three units are combinational by default (``latency == 0``). :class:`FDiv`, the critical path
of the design, can be split by registers after chosen divider iterations (``cuts``); :class:`FP2F`
after its magnitude (``"abs"``) and after level k of its normaliser (``"l<k>"``, the level that
shifts by 2**k), :class:`F2FP` after its exponent distance, after each level of its alignment
shifter, after the shifter and after its rounding (``"dist"``, ``"level<k>"``, ``"shift"``,
``"round"``).
"""

import functools
import operator

from amaranth.hdl import Cat, Const, Module, Mux, Signal, signed
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from .pipeline import check_reset, data_register

__all__ = ["FP2F", "FDiv", "F2FP", "check_unit_cuts"]

#: Width of a binary32 significand including the hidden bit.
_SIG = 24
#: Exponent bias of binary32.
_BIAS = 127
#: Largest and smallest unbiased exponent of a normal binary32 number.
_EMAX = 127
_EMIN = -126


def _index(value, name):
    """Coerce ``value`` to ``int`` (no bool, no float), naming the parameter on failure."""
    if isinstance(value, bool):
        raise TypeError(f"{name} must be an integer, not {value!r}")
    try:
        return operator.index(value)
    except TypeError:
        raise TypeError(f"{name} must be an integer, not {value!r}") from None


def check_unit_cuts(cuts, allowed):
    """Validate the named ``cuts`` of a unit (a subset of ``allowed``); return a tuple."""
    if isinstance(cuts, (str, bytes)) or not hasattr(cuts, "__iter__"):
        raise TypeError(f"cuts must be a tuple of names from {list(allowed)}, not {cuts!r}")
    cuts = tuple(cuts)
    for c in cuts:
        if c not in allowed:
            raise ValueError(f"cuts: unknown cut {c!r}; allowed: {', '.join(allowed)}")
    if len(set(cuts)) != len(cuts):
        raise ValueError(f"cuts: repeated cut in {list(cuts)}")
    return cuts


def _reg(m, value, name, *, reset):
    """A register of ``value`` loaded on every clock (``sync``); ``reset`` as
    :func:`hdl_gen.pipeline.data_register`."""
    reg = data_register(value.shape(), name=name, reset=reset)
    m.d.sync += reg.eq(value)
    return reg


def _pack_operands(exp, sig, guard, sticky, zero=None) -> tuple:
    """``(base, sig, round_up)``, the operands of the packing adder of :func:`_round_pack`:
    ``(exp - 1) << 23``, the significand and the RNE increment ``guard AND (sticky OR lsb)``;
    with ``zero`` (a 1-bit value) each of them 0 where it is set, so that their sum is the
    packed zero and no multiplexer follows the adder."""
    base = (exp - 1) << (_SIG - 1)
    if zero is None:
        # RNE: round_up = guard AND (sticky OR lsb)
        return base, sig, guard & (sticky | sig[0])
    return Mux(zero, 0, base), Mux(zero, 0, sig), ~zero & guard & (sticky | sig[0])


def _round_pack(m, exp, sig, guard, sticky, name, zero=None):
    """Round a normalised significand to nearest even and pack exponent and fraction.

    Returns a 31-bit signal ``{exponent, fraction}``. ``sig`` is the 24-bit significand with its
    hidden bit set, ``exp`` the biased exponent of ``sig`` (a signed value), ``guard`` the bit
    below the last kept bit and ``sticky`` the OR of all bits below the guard bit. Adding the
    significand (hidden bit included) to ``(exp - 1) << 23`` and then the rounding increment lets
    a carry out of the significand propagate into the exponent field. ``zero``: the packed value
    is 0 where it is set (:func:`_pack_operands`).
    """
    packed = Signal(31, name=f"{name}_packed")
    base, sig, round_up = _pack_operands(exp, sig, guard, sticky, zero)
    if zero is not None:
        named = Signal(31, name=f"{name}_base")
        m.d.comb += named.eq(base)
        base = named
    # {E, fraction} = ((E - 1) << 23) + sig + round_up   (a carry ripples into E)
    m.d.comb += packed.eq(base + sig + round_up)
    return packed


class FP2F(wiring.Component):
    """Fixed-point to binary32 conversion with round-to-nearest-even (FP2F, paper §4.2.3).

    Converts the two's-complement integer ``value`` in units of ``2**-frac_bits`` to the binary32
    number nearest to it::

        result = fl32(value * 2**-frac_bits)        ties to even (RNE); value = 0 gives +0.0

    The hardware takes the magnitude, counts its leading zeros while shifting it left
    (a logarithmic normaliser), keeps 24 bits, rounds with guard and sticky bits and lets the
    rounding carry ripple into the exponent. The constant offset ``frac_bits`` is folded into
    the exponent, so no run-time scaling is needed. Every W-bit value is representable as a
    normal binary32 number after rounding (checked by the constructor), so the unit has no
    overflow, underflow or subnormal path.

    Latency 0 (combinational). Cost: a W-bit negation, ceil(log2 W) levels of W-bit 2:1
    multiplexers with zero detectors, an OR tree for the sticky bit and one 31-bit incrementer.

    Parameters
    ----------
    width : int
        W, width of the signed input, at least 2.
    frac_bits : int
        F, number of fractional bits of the input, ``width - 128 <= frac_bits <= 126`` so that
        every nonzero value times ``2**-F`` lies in the normal binary32 range.
    reset : str
        ``"all"`` (default) or ``"control"``: the unit's registers carry no reset
        (:data:`hdl_gen.pipeline.RESETS`).

    Attributes
    ----------
    value : In(signed(width))
        Fixed-point input, two's complement.
    result : Out(32)
        binary32 bit pattern of the rounded value.
    """

    #: Normaliser levels a unit can have (shifts by 2**7 ... 2**0).
    LEVELS = 8
    #: Register cut points of the unit: after the magnitude, after the zero test of normaliser
    #: level k (``z<k>``, before its multiplexer) and after level k (``l<k>``, the one that
    #: shifts by 2**k; a level the width does not have is a register before the first), after
    #: the rounding decision (``g``: guard, sticky and the RNE increment bit, before the
    #: 31-bit increment).
    CUTS = (("abs",) + tuple(c for k in reversed(range(LEVELS)) for c in (f"z{k}", f"l{k}"))
            + ("g",))

    def __init__(self, *, width, frac_bits, cuts=(), reset="all"):
        self._reset = check_reset(reset)
        self._cuts = check_unit_cuts(cuts, self.CUTS)
        width = _index(width, "width")
        frac_bits = _index(frac_bits, "frac_bits")
        if width < 2:
            raise ValueError(f"width must be at least 2, not {width!r}")
        # smallest nonzero magnitude 2**-F >= 2**-126; largest 2**(W-1-F) <= 2**127
        lo, hi = width - 1 - _EMAX, -_EMIN
        if not lo <= frac_bits <= hi:
            raise ValueError(
                f"frac_bits must be in [{lo}, {hi}] for width {width} so that every value "
                f"* 2**-frac_bits is a normal binary32 number, not {frac_bits!r}")
        self._width = width
        self._frac_bits = frac_bits
        super().__init__({"value": In(signed(width)), "result": Out(32)})

    @property
    def width(self):
        """int: W, width of the signed input."""
        return self._width

    @property
    def frac_bits(self):
        """int: F, fractional bits of the input."""
        return self._frac_bits

    @property
    def cuts(self):
        """tuple of str: register cuts (``"abs"``, ``"z<k>"``, ``"l<k>"``, ``"g"``)."""
        return self._cuts

    @property
    def latency(self):
        """int: clock cycles from ``value`` to ``result`` (``len(cuts)``; 0 by default)."""
        return len(self._cuts)

    def elaborate(self, platform):
        m = Module()
        reg = functools.partial(_reg, m, reset=self._reset)
        w = self._width

        # sign and magnitude: |value| fits W unsigned bits (also for -2**(W-1))
        sign = Signal()
        mag = Signal(w)
        m.d.comb += sign.eq(self.value[-1])
        if self._cuts:
            # a cut unit (a deep pipeline): |value| = (value XOR sign) + sign, one adder, and
            # value = 0 tested beside it, not after it
            m.d.comb += mag.eq((self.value.as_unsigned() ^ sign.replicate(w)) + sign)
            is_zero = self.value == 0
        else:
            m.d.comb += mag.eq(Mux(sign, -self.value, self.value))
            is_zero = None

        # normalise: norm = mag << lz, lz = leading zeros (one level per bit of lz)
        lz_bits = (w - 1).bit_length()
        if is_zero is None:
            is_zero = mag == 0
        norm = mag
        if self._cuts:
            # register cuts after |value| and before the levels the width does not have
            early = [c for c in self._cuts
                     if c == "abs" or (c[0] in "lz" and int(c[1:]) >= lz_bits)]
            for j, _ in enumerate(early):
                sign, norm = reg(sign, f"r_abs{j}_sign"), reg(norm, f"r_abs{j}_mag")
                is_zero = reg(is_zero, f"r_abs{j}_zero")
        lz = []
        for k in reversed(range(lz_bits)):
            step = 1 << k
            shift = norm[w - step:] == 0
            if f"z{k}" in self._cuts:
                # register cut after level k's zero test: its result beside the cut's data
                sign, norm = reg(sign, f"r_z{k}_sign"), reg(norm, f"r_z{k}_norm")
                is_zero, shift = reg(is_zero, f"r_z{k}_zero"), reg(shift, f"r_z{k}_shift")
                lz = [reg(b, f"r_z{k}_lz{j}") for j, b in enumerate(lz)]
            shifted = Signal(w, name=f"norm{k}")
            m.d.comb += shifted.eq(Mux(shift, norm << step, norm))
            lz.append(shift)
            norm = shifted
            if f"l{k}" in self._cuts:
                # register cut after level k: sign, partly normalised magnitude, lz bits, zero
                sign, norm = reg(sign, f"r_l{k}_sign"), reg(norm, f"r_l{k}_norm")
                is_zero = reg(is_zero, f"r_l{k}_zero")
                lz = [reg(b, f"r_l{k}_lz{j}") for j, b in enumerate(lz)]
        lz = Cat(*reversed(lz)) if lz else Const(0, 1)

        # biased exponent of the MSB: E = (W - 1 - lz) - F + 127
        exp = Signal(signed(10))
        m.d.comb += exp.eq(w - 1 - self._frac_bits + _BIAS - lz)

        # split: sig = top 24 bits, guard = next bit, sticky = OR of the rest (zero-padded)
        pad = max(0, _SIG + 2 - w)
        ext = Cat(Const(0, pad), norm) if pad else norm
        n = len(ext)
        sig = ext[n - _SIG:]
        guard = ext[n - _SIG - 1]
        sticky = ext[:n - _SIG - 1].any()

        if "g" in self._cuts:
            # register cut after the rounding decision: the increment bit RNE gives, sig, E
            up = Signal()
            m.d.comb += up.eq(guard & (sticky | sig[0]))
            sign, is_zero = reg(sign, "r_g_sign"), reg(is_zero, "r_g_zero")
            exp, sig, guard = reg(exp, "r_g_exp"), reg(sig, "r_g_sig"), reg(up, "r_g_up")
            sticky = Const(1, 1)            # round_up = up & (1 | lsb) = up

        if self._cuts:
            # a cut unit: value = 0 (+0.0) applied to the packing adder's operands, so that
            # the adder is the stage's last logic
            packed = _round_pack(m, exp, sig, guard, sticky, "fp2f", zero=is_zero)
            m.d.comb += self.result.eq(Cat(packed, sign & ~is_zero))
            return m

        # RNE and packing, carry into the exponent
        packed = _round_pack(m, exp, sig, guard, sticky, "fp2f")

        # value = 0 gives +0.0
        m.d.comb += self.result.eq(Mux(is_zero, 0, Cat(packed, sign)))
        return m


class FDiv(wiring.Component):
    """binary32 division with round-to-nearest-even (paper §4.2.3).

    ::

        q = fl32(a / b)        IEEE-754 binary32 division, ties to even (RNE)

    Domain (the one the TS-FIM needs): ``a`` normal or zero, either sign; ``b`` normal. The sign
    of ``q`` is ``sign(a) XOR sign(b)`` (``b`` is positive in the TS-FIM). If the exponent field
    of ``a`` or ``b`` is zero (a zero, or a subnormal, which is read as zero), ``q`` is a zero
    with that sign; in particular ``b = 0`` gives ``q = +-0`` (the TS-FIM selects VD = 0 itself
    when the denominator is zero, so this value is never used). Infinities and NaNs are not handled. Results are assumed
    normal: in the TS-FIM ``|a|`` and ``b`` lie between 2**-48 and 2**60, so ``|q|`` lies between
    2**-108 and 2**108, far from overflow and underflow; outside that domain the exponent field
    wraps and ``q`` is meaningless.

    The significands (hidden bit included) ``Ma``, ``Mb`` in [1, 2) are divided by a 26-step
    restoring divider: step i produces the quotient bit of weight 2**-i,
    ``q_i = (R_i >= Mb)``, ``R_(i+1) = 2 * (R_i - q_i * Mb)``, ``R_0 = Ma``. The quotient
    ``Ma / Mb`` lies in (0.5, 2); 26 bits give 24 significant bits plus a guard bit in both
    cases, and ``R_26 != 0`` is the sticky bit. The quotient is normalised by one position, rounded
    to nearest even with the carry rippling into the exponent. Because an exact quotient of two
    24-bit significands never ends exactly halfway, ties cannot occur and the sticky bit decides
    every case with the guard bit set.

    With cuts (a deep pipeline) the steps are non-restoring: they carry ``T_i = R_i - Mb`` in
    ``[-Mb, Mb)``, ``T_0 = Ma - Mb``, ``T_(i+1) = 2 T_i - Mb`` if ``q_i`` else ``2 T_i + Mb``,
    ``q_i = (T_i >= 0)``: the same quotient bits, one adder per step whose operation the last
    sign selects, and no multiplexer after it. That form has no sticky bit: with no ties, a
    guard bit of 1 always has a remainder below it (``Ma * 2**24 / Mb`` and ``Ma * 2**25 / Mb``
    are never odd integers: no power of two above 2**23 divides ``Mb``), so rounding up is the
    guard bit itself.

    Latency ``len(cuts)``; 0 (combinational) by default. ``cuts`` lists the divider steps
    (0 to 25) after which the partial remainder (``T_i`` with cuts), the partial quotient, the
    divisor, sign, exponent and zero flag are registered in the ``sync`` domain, so a pipeline
    can split the divider; a new operand pair is accepted every clock. The cut :data:`NORM`
    (26) registers the packing adder's operands after the normalisation and the rounding
    decision (the zero operand applied to them), so that the last stage is that one adder.
    Cost: 26 stages of a 26-bit subtractor and a 24-bit 2:1 multiplexer (with cuts: a 26-bit
    adder and its operand's 26 XOR LUTs), a 10-bit exponent subtractor and a 31-bit
    incrementer (Yosys ``synth_ecp5``: about 720 LUT4 and 360 CCU2C, combinational), plus
    62 + i flip-flops for a cut after step i (25-bit remainder, i + 1 quotient bits, 24-bit
    divisor, sign, zero flag, 10-bit exponent).

    Parameters
    ----------
    cuts : tuple of int
        Divider steps after which a register is inserted, strictly increasing, each in
        ``[0, 25]``, and :data:`NORM`. Default ``()``: combinational.
    reset : str
        ``"all"`` (default) or ``"control"``: the unit's registers carry no reset
        (:data:`hdl_gen.pipeline.RESETS`).

    Attributes
    ----------
    a : In(32)
        Dividend, binary32 bit pattern.
    b : In(32)
        Divisor, binary32 bit pattern.
    q : Out(32)
        Quotient, binary32 bit pattern.
    """

    #: Number of restoring-divider steps (quotient bits 2**0 ... 2**-25).
    STEPS = _SIG + 2
    #: The cut after the normalisation and rounding decision, before the packing adder.
    NORM = STEPS

    def __init__(self, *, cuts=(), reset="all"):
        self._reset = check_reset(reset)
        if isinstance(cuts, (str, bytes)) or not hasattr(cuts, "__iter__"):
            raise TypeError(f"cuts must be a tuple of integers, not {cuts!r}")
        cuts = tuple(_index(c, "cuts") for c in cuts)
        for c in cuts:
            if not 0 <= c <= self.NORM:
                raise ValueError(
                    f"cuts must hold divider steps in [0, {self.STEPS - 1}] or the "
                    f"normalisation {self.NORM}, not {c!r}")
        if any(x >= y for x, y in zip(cuts, cuts[1:])):
            raise ValueError(f"cuts must be strictly increasing, not {cuts!r}")
        self._cuts = cuts
        super().__init__({"a": In(32), "b": In(32), "q": Out(32)})

    @property
    def cuts(self):
        """tuple of int: divider steps followed by a register."""
        return self._cuts

    @property
    def latency(self):
        """int: clock cycles from ``a``, ``b`` to ``q`` (``len(cuts)``)."""
        return len(self._cuts)

    def elaborate(self, platform):
        m = Module()

        # unpack: M = 1.fraction (24 bits), E biased, zero when the exponent field is 0
        sign = Signal()
        zero = Signal()
        exp = Signal(signed(10))
        ma = Signal(_SIG)
        mb = Signal(_SIG)
        a_exp, b_exp = self.a[23:31], self.b[23:31]
        m.d.comb += [
            sign.eq(self.a[31] ^ self.b[31]),
            zero.eq((a_exp == 0) | (b_exp == 0)),
            ma.eq(Cat(self.a[:23], 1)),
            mb.eq(Cat(self.b[:23], 1)),
        ]
        # exponent of the quotient before normalisation: E = Ea - Eb + 127
        m.d.comb += exp.eq(a_exp - b_exp + _BIAS)

        if self._cuts:
            # no sticky bit: a remainder is left whenever the guard bit is set (no ties)
            quot, mb, sign, zero, exp = self._nonrestoring(m, ma, mb, sign, zero, exp)
            qv = Signal(self.STEPS)
            sticky0 = Const(1, 1)
            m.d.comb += qv.eq(Cat(*reversed(quot)))      # qv[25] has weight 2**0
        else:
            quot, rem = self._restoring(m, ma, mb)
            # quotient Q = sum q_i 2**-i in (0.5, 2); sticky0 = (R_26 != 0)
            qv = Signal(self.STEPS)
            sticky0 = Signal()
            m.d.comb += [
                qv.eq(Cat(*reversed(quot))),          # qv[25] has weight 2**0
                sticky0.eq(rem != 0),
            ]

        # normalise: Q >= 1 keeps qv[25:2]; Q < 1 shifts left once and E -= 1
        top = qv[-1]
        sig = Signal(_SIG)
        guard = Signal()
        sticky = Signal()
        exp_n = Signal(signed(10))
        m.d.comb += [
            sig.eq(Mux(top, qv[2:], qv[1:-1])),
            guard.eq(Mux(top, qv[1], qv[0])),
            sticky.eq(Mux(top, qv[0] | sticky0, sticky0)),
            exp_n.eq(exp - ~top),
        ]

        if self.NORM in self._cuts:
            # register cut before the packing adder: its operands {E - 1, 0} and the
            # significand, the RNE increment (all 0 for a zero operand), the sign
            reset = self._reset
            base = data_register(31, name="norm_base", reset=reset)
            r_sig = data_register(_SIG, name="norm_sig", reset=reset)
            r_up = data_register(1, name="norm_up", reset=reset)
            r_sign = data_register(1, name="norm_sign", reset=reset)
            ops = _pack_operands(exp_n, sig, guard, sticky, zero)
            m.d.sync += [base.eq(ops[0]), r_sig.eq(ops[1]), r_up.eq(ops[2]), r_sign.eq(sign)]
            packed = Signal(31, name="fdiv_packed")
            # {E, fraction} = ((E - 1) << 23) + sig + round_up   (a carry ripples into E)
            m.d.comb += [packed.eq(base + r_sig + r_up), self.q.eq(Cat(packed, r_sign))]
            return m

        # RNE and packing, carry into the exponent
        packed = _round_pack(m, exp_n, sig, guard, sticky, "fdiv")

        # zero operand (exponent field 0) gives a signed zero
        m.d.comb += self.q.eq(Cat(Mux(zero, 0, packed), sign))
        return m

    def _restoring(self, m, ma, mb):
        """The combinational form: ``STEPS`` restoring steps; the quotient bits, weight 2**0
        first, and the last remainder ``R_26``."""
        rem = Signal(_SIG + 1, name="rem_in")
        m.d.comb += rem.eq(ma)
        quot = []
        for i in range(self.STEPS):
            # divider step i: q_i = (R_i >= Mb), R_(i+1) = 2 * (R_i - q_i * Mb)
            diff = rem - mb
            bit = ~diff[-1]
            nxt = Signal(_SIG + 1, name=f"rem{i}")
            m.d.comb += nxt.eq(Cat(0, Mux(bit, diff[:_SIG], rem[:_SIG])))
            quot.append(bit)
            rem = nxt
        return quot, rem

    def _nonrestoring(self, m, ma, mb, sign, zero, exp):
        """The form with cuts: ``STEPS`` non-restoring steps, the registers after the chosen
        ones. Returns the quotient bits (weight 2**0 first), and Mb, sign, E and zero of the
        last cut."""
        # T_i = R_i - Mb, the restoring step's difference, in [-Mb, Mb): T_0 = Ma - Mb,
        # T_(i+1) = 2 T_i - Mb if q_i else 2 T_i + Mb, q_i = (T_i >= 0). The quotient bits are
        # the restoring divider's; each step is one adder whose operation the last sign
        # selects, no multiplexer after it. The registers keep T's signs s_i = 1 - q_i, so
        # that no inverter follows the carry chain.
        t = Signal(signed(_SIG + 1), name="t0")
        m.d.comb += t.eq(ma - mb)
        signs = [t[-1]]
        stage = 0
        for i in range(self.STEPS):
            if i:
                s = signs[-1]
                mb2 = Cat(mb, Const(0, 2))
                op = Signal(signed(_SIG + 2), name=f"op{i}")
                m.d.comb += op.eq(Mux(s, mb2, ~mb2))
                nxt = Signal(signed(_SIG + 1), name=f"t{i}")
                # 2 T + q + (Mb XOR q): 2 T - Mb for q = 1, 2 T + Mb for q = 0
                m.d.comb += nxt.eq(Cat(~s, t).as_signed() + op)
                t = nxt
                signs.append(t[-1])
            if i in self._cuts:
                # register cut after step i: T, the signs so far, Mb, sign, E, zero
                stage += 1
                t, sgn, mb, sign, zero, exp = (
                    _reg(m, v, f"stage{stage}_{name}", reset=self._reset) for v, name in (
                        (t, "rem"), (Cat(*signs), "sgn"), (mb, "mb"), (sign, "sign"),
                        (zero, "zero"), (exp, "exp")))
                signs = [sgn[j] for j in range(len(signs))]
        return [~b for b in signs], mb, sign, zero, exp


class F2FP(wiring.Component):
    """binary32 to fixed-point conversion, round half up and saturate (F2FP, paper §4.2.3).

    ::

        value = sat(floor(f * 2**n + 1/2), -2**n, 2**n - 1)        [s(n+1).n]

    "Half up" is towards +infinity for negative ``f`` too (``f * 2**n = -2.5`` gives -2). On the
    sign-magnitude input this is ``|f| * 2**n`` rounded half up for ``f >= 0`` and
    ``-(|f| * 2**n rounded half down)`` for ``f < 0``: the magnitude is rounded up when the guard
    bit is set and, for negative ``f``, some lower bit is set too. ``|f| >= 1`` (including
    infinities and NaNs) saturates according to the sign; zeros, subnormals and any
    ``|f| < 2**-(n+1)`` give 0.

    The significand is placed with one fractional bit below the output LSB and shifted right by
    the exponent distance with a logarithmic shifter that ORs the bits it drops into the sticky
    bit.

    Latency 0 (combinational). Cost: an (n+1)-bit logarithmic right shifter with sticky
    collection (ceil(log2(n+1)) levels), an (n+1)-bit incrementer, an (n+1)-bit negation and
    the saturation multiplexers. With cuts (a deep pipeline) the increment and the negation are
    one (n+2)-bit adder, ``sign ? ~h + (1 - inc) : h + inc``, so that the rounding and the sign
    take one adder delay after the shifter and only multiplexers follow the ``round`` cut.

    Parameters
    ----------
    n : int
        N, fractional bits of the output, ``1 <= n <= 125``.
    reset : str
        ``"all"`` (default) or ``"control"``: the unit's registers carry no reset
        (:data:`hdl_gen.pipeline.RESETS`).

    Attributes
    ----------
    f : In(32)
        binary32 bit pattern.
    value : Out(signed(n + 1))
        ``f`` in units of ``2**-n``, rounded half up and saturated.
    """

    #: Register cut points of the unit: after the exponent distance (``dist``), after the
    #: shifter's level k (``level<k>``, every level but the last, :meth:`cuts_of`), after the
    #: alignment shifter (``shift``), after the rounding (``round``).
    CUTS = ("dist",) + tuple(f"level{k}" for k in range(6)) + ("shift", "round")

    @staticmethod
    def cuts_of(n) -> tuple:
        """The cut points of the unit for N = ``n``, in order: :data:`CUTS` with the levels of
        its ``n.bit_length()``-level shifter."""
        return ("dist",) + tuple(f"level{k}" for k in range(n.bit_length() - 1)) + (
            "shift", "round")

    def __init__(self, *, n, cuts=(), reset="all"):
        self._reset = check_reset(reset)
        n = _index(n, "n")
        if not 1 <= n <= 125:
            raise ValueError(f"n must be in [1, 125], not {n!r}")
        self._cuts = check_unit_cuts(cuts, self.cuts_of(n))
        self._n = n
        super().__init__({"f": In(32), "value": Out(signed(n + 1))})

    @property
    def n(self):
        """int: N, fractional bits of the output."""
        return self._n

    @property
    def cuts(self):
        """tuple of str: register cuts (of :meth:`cuts_of`)."""
        return self._cuts

    @property
    def latency(self):
        """int: clock cycles from ``f`` to ``value`` (``len(cuts)``; 0 by default)."""
        return len(self._cuts)

    def elaborate(self, platform):
        m = Module()
        reg = functools.partial(_reg, m, reset=self._reset)
        n = self._n

        sign = self.f[31]
        f_exp = self.f[23:31]
        sig = Cat(self.f[:23], 1)

        # distance below 2**-1: t = 126 - E, |f| = sig * 2**(-24 - t), t >= 0 when |f| < 1
        big = Signal()
        t = Signal(8)
        m.d.comb += [
            big.eq(f_exp >= _BIAS),
            t.eq(_BIAS - 1 - f_exp),
        ]
        # the cuts inside the shifter carry tiny (t > n) with it; without them it is formed
        # after the shifter
        early = any(c not in ("shift", "round") for c in self._cuts)
        tiny = None
        if early:
            tiny = Signal()
            # with the cut dist, t > n from the exponent itself, beside t (E >= 127 is big,
            # which takes priority): the cut closes one adder, not two in series
            m.d.comb += tiny.eq(f_exp < _BIAS - 1 - n if "dist" in self._cuts else t > n)

        # align: 2 * |f| * 2**n = sig * 2**(n + 1 - 24 - t); start at t = 0 with sticky bits
        #   half = floor(sig * 2**(n + 1 - 24)), sticky = OR of the dropped bits
        lead = n + 1 - _SIG
        if lead >= 0:
            half = Cat(Const(0, lead), sig)
            sticky = Const(0, 1)
        else:
            half = sig[-lead:]
            sticky = sig[:-lead].any()
        width = n + 1           # 2 * |f| * 2**n < 2**(n + 1) when t >= 0

        def cut(name, half, sticky, t, sign, big, tiny):
            # register cut: the aligned bits so far, sticky, the distance, sign, big, tiny
            if name not in self._cuts:
                return half, sticky, t, sign, big, tiny
            return tuple(reg(v, f"r_{name}_{k}") for v, k in zip(
                (half, sticky, t, sign, big, tiny), ("half", "sticky", "t", "sign", "big",
                                                     "tiny")))

        half, sticky, t, sign, big, tiny = cut("dist", half, sticky, t, sign, big, tiny)
        # shift right by t, t <= n (larger t gives 0): one level per bit of t, ORing dropped bits
        levels = n.bit_length()
        for k in range(levels):
            step = 1 << k
            sh = Signal(width, name=f"half{k}")
            st = Signal(name=f"sticky{k}")
            dropped = half[:step].any() if step <= len(half) else half.any()
            m.d.comb += [
                sh.eq(Mux(t[k], half >> step, half)),
                st.eq(sticky | (t[k] & dropped)),
            ]
            half, sticky = sh, st
            if k < levels - 1:
                half, sticky, t, sign, big, tiny = cut(f"level{k}", half, sticky, t, sign, big,
                                                       tiny)
        if not early:
            tiny = Signal()
            m.d.comb += tiny.eq(t > n)
        if "shift" in self._cuts:
            # register cut after the shifter: aligned bits, sticky, sign, big, tiny
            half, sticky = reg(half, "r_shift_half"), reg(sticky, "r_shift_sticky")
            sign, big = reg(sign, "r_shift_sign"), reg(big, "r_shift_big")
            tiny = reg(tiny, "r_shift_tiny")

        self._round_saturate(m, reg, half, sticky, sign, big, tiny)
        return m

    def _round_saturate(self, m, reg, half, sticky, sign, big, tiny):
        """Round the aligned bits half up, apply the sign and saturate into ``value``."""
        n = self._n
        # round half up on f: magnitude += guard AND (sticky OR f >= 0)
        guard = half[0]
        lo, hi = -(1 << n), (1 << n) - 1
        if self._cuts:
            # a cut unit (a deep pipeline) rounds and applies the sign in one adder:
            #   signed = sign ? -(h + inc) = ~h + (1 - inc) : h + inc,  h = |f|·2^n truncated
            inc = Signal()
            hx = Signal(signed(n + 2))
            val = Signal(signed(n + 2))
            m.d.comb += [inc.eq(guard & (sticky | ~sign)), hx.eq(half[1:]),
                         val.eq(Mux(sign, ~hx, hx) + (inc ^ sign))]
            if "round" in self._cuts:
                # register cut after the rounding: signed value, sign, big, tiny
                val, sign = reg(val, "r_round_val"), reg(sign, "r_round_sign")
                big, tiny = reg(big, "r_round_big"), reg(tiny, "r_round_tiny")
        else:
            mag = Signal(n + 1)
            m.d.comb += mag.eq(half[1:] + (guard & (sticky | ~sign)))

        # sign and saturation to [-2**n, 2**n - 1]; tiny |f| gives 0
        with m.If(big):
            m.d.comb += self.value.eq(Mux(sign, lo, hi))
        with m.Elif(tiny):
            m.d.comb += self.value.eq(0)
        if self._cuts:
            # |f|·2^n rounds to 2^n at most, which only the positive side exceeds
            with m.Else():
                m.d.comb += self.value.eq(Mux(~sign & val[n], hi, val[:n + 1]))
        else:
            with m.Elif(sign):
                m.d.comb += self.value.eq(-mag)
            with m.Else():
                m.d.comb += self.value.eq(Mux(mag[-1], hi, mag))
