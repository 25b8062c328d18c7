"""A smooth membership function by a table of samples and linear interpolation.

docs/numerics.md §2.1 ("Smooth MFs"): the degree of a smooth MF (gaussmf, gbellmf, sigmf, …) on
the raw input R ``[s(N+1).N]`` is read from a table of ``2^b + 1`` samples S_i ``[u(M+1).M]``
(:class:`golden.general.smooth.TablePlan`, sized and filled by
:func:`golden.general.smooth.table_plan`) and interpolated linearly:

    u = R + 2^N                 (the sign bit inverted: offset binary, N + 1 bits)
    i = u >> (N + 1 − b)        (the top b bits)
    r = u mod 2^(N + 1 − b)     (the low N + 1 − b bits)
    μ = S_i + rhu((S_{i+1} − S_i)·r, N + 1 − b)

μ stays in [0, 2^M] (it lies between S_i and S_{i+1}), so no saturation is needed.
"""

from __future__ import annotations

from amaranth.hdl import Cat, Module, Signal, signed, unsigned
from amaranth.lib import wiring
from amaranth.lib.memory import Memory
from amaranth.lib.wiring import In, Out

from golden.general.smooth import TablePlan
from golden.spec import N_RANGE
from golden.validate import check_int

from .constmul import rhu

__all__ = ["TableMF", "table_words"]


def table_words(plan: TablePlan):
    """The ROM contents of ``plan``: ``(words, s_width, d_width)``.

    Word i holds S_i in its low ``s_width = M + 1`` bits and, above them, the difference
    ``D_i = S_{i+1} − S_i`` in two's complement on ``d_width`` bits (the narrowest signed width
    of every D_i); there are 2^b words. For b = N + 1 (no interpolation) ``d_width`` is 0 and the
    words are S_0 .. S_{2^b − 1}.
    """
    if not isinstance(plan, TablePlan):
        raise TypeError(f"plan must be a golden.general.smooth.TablePlan, not {plan!r}")
    s = plan.samples
    s_width = plan.m + 1
    count = 1 << plan.b
    if plan.shift == 0:
        return tuple(s[:count]), s_width, 0
    d = [s[i + 1] - s[i] for i in range(count)]
    d_width = max(max(abs(v) for v in d).bit_length(), 1) + 1
    mask = (1 << d_width) - 1
    return tuple(s[i] | ((d[i] & mask) << s_width) for i in range(count)), s_width, d_width


class TableMF(wiring.Component):
    """A smooth membership function: table of samples and linear interpolation
    (docs/numerics.md §2.1; the MF kinds of MATLAB's Fuzzy Logic Toolbox).

    ``μ = S_i + rhu((S_{i+1} − S_i)·r, N + 1 − b)`` with ``i``, ``r`` the top b and the low
    N + 1 − b bits of ``R + 2^N``. The ROM word i holds S_i and ``D_i = S_{i+1} − S_i``
    (:func:`table_words`), so one read gives both; the product ``D_i·r`` is signed by unsigned.

    Parameters
    ----------
    plan : golden.general.smooth.TablePlan
        The table (b, samples, M) from :func:`golden.general.smooth.table_plan`.
    n : int
        Input resolution N; must be the plan's.
    registered : bool
        False (default): the ROM is read asynchronously, latency 0. True: the ROM read and the
        in-segment position r are registered (``sync``), latency 1, so that the synthesis
        tool may put the table in block RAM (which reads synchronously).

    Attributes
    ----------
    x : In(signed(N + 1))
        Raw input R, ``[s(N+1).N]``.
    mu : Out(unsigned(M + 1))
        Membership degree ``[u(M+1).M]``, 1.0 = 2^M.

    Notes
    -----
    Latency 0 (combinational), 1 with ``registered=True`` (``latency`` property).
    Cost: a ROM of 2^b words of ``M + 1 + d_width`` bits (read asynchronously by default, so
    the synthesis tool builds it from LUTs or distributed RAM; registered, it may also choose
    block RAM), one ``d_width × (N + 1 − b)`` signed-by-unsigned multiplier, one rounding
    adder and one adder. For b = N + 1 the table holds every input: no multiplier, no adder.
    """

    def __init__(self, *, plan, n, registered=False):
        if not isinstance(plan, TablePlan):
            raise TypeError(f"plan must be a golden.general.smooth.TablePlan, not {plan!r}")
        self._n = check_int("n", n, *N_RANGE)
        if self._n != plan.n:
            raise ValueError(f"n must be the plan's resolution {plan.n}, not {n}")
        if not 1 <= plan.b <= plan.n + 1 or len(plan.samples) != (1 << plan.b) + 1:
            raise ValueError(f"plan {plan.name!r}: needs 2^b + 1 samples with 1 <= b <= N + 1, "
                             f"not b={plan.b} and {len(plan.samples)} samples")
        one = 1 << plan.m
        if any(not 0 <= s <= one for s in plan.samples):
            raise ValueError(f"plan {plan.name!r}: samples must be in [0, 2^M] = [0, {one}]")
        if not isinstance(registered, bool):
            raise TypeError(f"registered must be True or False, not {registered!r}")
        self._registered = registered
        self._plan = plan
        self._words, self._s_width, self._d_width = table_words(plan)
        super().__init__({"x": In(signed(self._n + 1)), "mu": Out(unsigned(plan.m + 1))})

    @property
    def plan(self) -> TablePlan:
        """The table of this MF."""
        return self._plan

    @property
    def n(self) -> int:
        return self._n

    @property
    def registered(self) -> bool:
        """True when the ROM read is registered (latency 1)."""
        return self._registered

    @property
    def latency(self) -> int:
        """Clock cycles from x to mu: 0 (combinational), 1 when ``registered``."""
        return int(self._registered)

    def elaborate(self, platform):
        m = Module()
        n, b, sh = self._n, self._plan.b, self._plan.shift
        sw, dw = self._s_width, self._d_width

        # u = R + 2^N: the sign bit inverted (offset binary)
        u = Signal(unsigned(n + 1), name="u")
        m.d.comb += u.eq(Cat(self.x[:n], ~self.x[n]))

        m.submodules.rom = rom = Memory(shape=unsigned(sw + dw), depth=len(self._words),
                                        init=self._words)
        rd = rom.read_port(domain="sync" if self._registered else "comb")
        # i = u >> (N + 1 − b)
        m.d.comb += rd.addr.eq(u[sh:])
        s_i = Signal(unsigned(sw), name="s_i")
        m.d.comb += s_i.eq(rd.data[:sw])
        if sh == 0:
            # a full table: μ = S_i
            m.d.comb += self.mu.eq(s_i)
            return m

        d_i = Signal(signed(dw), name="d_i")
        r = Signal(unsigned(sh), name="r")
        prod = Signal(signed(dw + sh + 1), name="prod")
        step = Signal(signed(dw + 1), name="step")
        # D_i = S_{i+1} − S_i, r = u mod 2^(N + 1 − b)
        m.d.comb += d_i.eq(rd.data[sw:].as_signed())
        if self._registered:
            # r delayed with the ROM read
            m.d.sync += r.eq(u[:sh])
        else:
            m.d.comb += r.eq(u[:sh])
        # D_i·r (signed by unsigned)
        m.d.comb += prod.eq(d_i * r)
        # rhu(D_i·r, N + 1 − b): between 0 and D_i
        m.d.comb += step.eq(rhu(prod, sh))
        # μ = S_i + rhu(·) in [0, 2^M]: the low M + 1 bits are the value
        m.d.comb += self.mu.eq((s_i + step)[:sw])
        return m
