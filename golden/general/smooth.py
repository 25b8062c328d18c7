"""Membership functions in physical units (MATLAB's definitions) and the table of a smooth MF.

:func:`exact_mf` is the float64 value of every MF kind of :data:`golden.general.system.MF_POINTS`,
with the parameter orders and the case rules of MATLAB's Fuzzy Logic Toolbox (its ``*mf.m``
files and the ``evalfis`` core agree on all of them):

==========  =====================  ==========================================================
kind        MATLAB, parameters     value
==========  =====================  ==========================================================
``rt``      (c, d)                 1 for x ≤ c, (d − x)/(d − c), 0 for x ≥ d
``lt``      (e, f)                 0 for x ≤ e, (x − e)/(f − e), 1 for x ≥ f
``tri``     trimf [a b c]          min(rise(a, b), fall(b, c))
``trap``    trapmf [a b c d]       min(rise(a, b), fall(c, d))
``gauss``   gaussmf [σ c]          exp(−(x − c)²/(2σ²))                       (σ ≠ 0)
``gauss2``  gauss2mf [σ1 c1 σ2 c2] g1·g2, g1 = gauss(σ1, c1) for x ≤ c1 else 1,
                                   g2 = gauss(σ2, c2) for x ≥ c2 else 1          (σ1, σ2 ≠ 0)
``gbell``   gbellmf [a b c]        1/(1 + (((x − c)/a)²)^b); at x = c: 0.5 if b = 0, 0 if
                                   b < 0                                          (a ≠ 0)
``sig``     sigmf [a c]            1/(1 + exp(−a(x − c)))
``dsig``    dsigmf [a1 c1 a2 c2]   |sig(a1, c1) − sig(a2, c2)|   (MATLAB takes the absolute
                                   value, it does not clip)
``psig``    psigmf [a1 c1 a2 c2]   sig(a1, c1)·sig(a2, c2)
``z``       zmf [a b]              a < b: 1 for x ≤ a; 1 − 2((x − a)/(b − a))² for
                                   x ≤ (a + b)/2; 2((b − x)/(b − a))² for x ≤ b; 0 beyond.
                                   a ≥ b: 1 for x ≤ (a + b)/2, else 0
``s``       smf [a b]              a < b: 0 for x ≤ a; 2((x − a)/(b − a))² for
                                   x ≤ (a + b)/2; 1 − 2((b − x)/(b − a))² for x ≤ b; 1
                                   beyond. a ≥ b: 1 for x ≥ (a + b)/2, else 0
``pi``      pimf [a b c d]         smf(a, b)·zmf(c, d)
==========  =====================  ==========================================================

rise(lo, hi) = clip((x − lo)/(hi − lo), 0, 1), and for a vertical edge (lo = hi) 1 for x ≥ lo,
else 0; fall(lo, hi) = clip((hi − x)/(hi − lo), 0, 1), and for lo = hi 1 for x ≤ hi, else 0
(MATLAB's trimf/trapmf, e.g. trimf [0 0 1] is 1 at x = 0).

The only parameters MATLAB refuses are σ = 0 (gaussmf, gauss2mf) and a = 0 (gbellmf); a
negative σ or a is the same curve as its magnitude (MATLAB squares it) and is accepted, as
are every other value (a = 0 in sigmf is the constant 0.5).

:func:`table_plan` sizes the table of samples of a smooth MF for the hardware
(docs/numerics.md §2.1) and :func:`table_degree` is its bit-exact degree.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from golden.spec import N_RANGE
from golden.validate import check_int

from .system import MF, PIECEWISE_KINDS, SMOOTH_KINDS

__all__ = ["exact_mf", "check_mf", "TablePlan", "table_plan", "table_degree",
           "table_raw_grid", "M_RANGE"]

#: Allowed fractional bits M of a table's degrees.
M_RANGE = (1, 40)


def check_mf(mf: MF) -> MF:
    """``mf`` if MATLAB accepts its parameters, else a one-line ValueError naming the MF.

    :class:`golden.general.system.MF` checks the number of parameters and the order of the
    piecewise points; this adds MATLAB's conditions on the smooth kinds (σ ≠ 0, a ≠ 0 of gbellmf).
    """
    if not isinstance(mf, MF):
        raise TypeError(f"mf must be a golden.general.MF, not {mf!r}")
    p = mf.params
    if mf.kind == "gauss" and p[0] == 0.0:
        raise ValueError(f"MF {mf.name!r} (gaussmf [sigma c]): sigma must be non-zero, not 0")
    if mf.kind == "gauss2":
        for j, label in ((0, "sig1"), (2, "sig2")):
            if p[j] == 0.0:
                raise ValueError(f"MF {mf.name!r} (gauss2mf [sig1 c1 sig2 c2]): {label} must "
                                 f"be non-zero, not 0")
    if mf.kind == "gbell" and p[0] == 0.0:
        raise ValueError(f"MF {mf.name!r} (gbellmf [a b c]): a must be non-zero, not 0")
    return mf


def _rise(x, lo, hi):
    if hi == lo:
        return (x >= lo).astype(np.float64)
    return np.clip((x - lo) / (hi - lo), 0.0, 1.0)


def _fall(x, lo, hi):
    if hi == lo:
        return (x <= hi).astype(np.float64)
    return np.clip((hi - x) / (hi - lo), 0.0, 1.0)


def _gauss(x, sigma, c):
    return np.exp(-np.square(x - c) / (2.0 * sigma * sigma))


def _sig(x, a, c):
    with np.errstate(over="ignore"):          # exp(large) = inf gives exactly 0
        return 1.0 / (1.0 + np.exp(-a * (x - c)))


def _smf(x, a, b):
    if a >= b:
        return (x >= (a + b) / 2.0).astype(np.float64)
    mid = (a + b) / 2.0
    w = b - a
    return np.where(x <= a, 0.0,
                    np.where(x <= mid, 2.0 * np.square((x - a) / w),
                             np.where(x <= b, 1.0 - 2.0 * np.square((b - x) / w), 1.0)))


def _zmf(x, a, b):
    if a >= b:
        return (x <= (a + b) / 2.0).astype(np.float64)
    mid = (a + b) / 2.0
    w = b - a
    return np.where(x <= a, 1.0,
                    np.where(x <= mid, 1.0 - 2.0 * np.square((x - a) / w),
                             np.where(x <= b, 2.0 * np.square((b - x) / w), 0.0)))


def _gbell(x, a, b, c):
    t = np.square((x - c) / a)
    with np.errstate(over="ignore", divide="ignore"):
        y = 1.0 / (1.0 + np.power(t, b))      # t^b = inf gives exactly 0
    if b <= 0:
        y = np.where(t == 0.0, 0.5 if b == 0 else 0.0, y)
    return y


def exact_mf(mf: MF, x) -> np.ndarray:
    """The float64 membership degree of ``mf`` at ``x`` (physical units), MATLAB's definition.

    Parameters
    ----------
    mf : golden.general.MF
        Any kind of :data:`~golden.general.system.MF_POINTS`; parameters in MATLAB's order.
    x : array_like of float
        Physical input values (finite).

    Returns
    -------
    numpy.ndarray of float64
        Same shape as ``x``, values in [0, 1].
    """
    check_mf(mf)
    x = np.asarray(x, dtype=np.float64)
    if not np.all(np.isfinite(x)):
        raise ValueError(f"MF {mf.name!r}: x must be finite (no NaN or infinity)")
    p = mf.params
    k = mf.kind
    if k == "rt":
        y = _fall(x, p[0], p[1])
    elif k == "lt":
        y = _rise(x, p[0], p[1])
    elif k == "tri":
        y = np.minimum(_rise(x, p[0], p[1]), _fall(x, p[1], p[2]))
    elif k == "trap":
        y = np.minimum(_rise(x, p[0], p[1]), _fall(x, p[2], p[3]))
    elif k == "gauss":
        y = _gauss(x, p[0], p[1])
    elif k == "gauss2":
        y1 = np.where(x <= p[1], _gauss(x, p[0], p[1]), 1.0)
        y2 = np.where(x >= p[3], _gauss(x, p[2], p[3]), 1.0)
        y = y1 * y2
    elif k == "gbell":
        y = _gbell(x, p[0], p[1], p[2])
    elif k == "sig":
        y = _sig(x, p[0], p[1])
    elif k == "dsig":
        y = np.abs(_sig(x, p[0], p[1]) - _sig(x, p[2], p[3]))
    elif k == "psig":
        y = _sig(x, p[0], p[1]) * _sig(x, p[2], p[3])
    elif k == "z":
        y = _zmf(x, p[0], p[1])
    elif k == "s":
        y = _smf(x, p[0], p[1])
    elif k == "pi":
        y = _smf(x, p[0], p[1]) * _zmf(x, p[2], p[3])
    else:                                      # pragma: no cover - MF validates the kind
        raise ValueError(f"MF {mf.name!r}: unknown kind {k!r}")
    return np.asarray(y, dtype=np.float64).reshape(x.shape)


# --------------------------------------------------------------------------------------------
# Tables (docs/numerics.md §2.1)
# --------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class TablePlan:
    """The table of one smooth MF on one input (docs/numerics.md §2.1).

    Attributes
    ----------
    b : int
        log2 of the number of segments: the table holds ``2^b + 1`` samples, one every
        ``2^(N+1-b)`` raw input steps (1 <= b <= N + 1).
    samples : tuple of int
        ``S_i = rhu_exact(μ(x_i)·2^M)``, i = 0 .. 2^b, x_i the physical value of
        ``R_i = -2^N + i·2^(N+1-b)`` (the last one, R = 2^N, lies one LSB past the input range).
    bound : float
        The error bound the table was sized for (default 2^-N).
    max_error : float
        The largest ``|μ·2^-M − μ_exact(x)|`` over every raw input R (measured, ≤ bound).
    m : int
        Fractional bits M of the degree (``[u(M+1).M]``, 1.0 = 2^M).
    n : int
        Input resolution N (raw inputs ``[-2^N, 2^N - 1]``).
    kind, name : str
        The MF's kind and name.
    rms_error : float
        The root mean square of the same error over every raw input.
    """

    b: int
    samples: tuple
    bound: float
    max_error: float
    m: int
    n: int
    kind: str
    name: str
    rms_error: float = float("nan")

    @property
    def shift(self) -> int:
        """``N + 1 - b``: the bits of the in-segment position r."""
        return self.n + 1 - self.b

    @property
    def size(self) -> int:
        """Number of samples, ``2^b + 1``."""
        return len(self.samples)

    def as_dict(self) -> dict:
        """The figures for a JSON sidecar or a report (no samples)."""
        return {"name": self.name, "kind": self.kind, "b": self.b, "samples": self.size,
                "bound": self.bound, "max_error": self.max_error, "rms_error": self.rms_error,
                "m": self.m, "n": self.n}


def table_raw_grid(n: int) -> np.ndarray:
    """Every raw input of an N-bit port, ``-2^N .. 2^N - 1`` (int64)."""
    n = check_int("n", n, *N_RANGE)
    return np.arange(-(1 << n), 1 << n, dtype=np.int64)


def _phys(scale, raw, n):
    """x = c + s·R·2^-N in float64 (``scale.to_phys``; s·R·2^-N is exact, s a power of two)."""
    if hasattr(scale, "to_phys"):
        return np.asarray(scale.to_phys(raw, n), dtype=np.float64)
    return float(scale.center) + float(scale.scale) * np.ldexp(raw.astype(np.float64), -n)


def _rhu_exact_scaled(mu: np.ndarray, m: int) -> np.ndarray:
    """round-half-up of the exact value mu·2^m (mu float64 in [0, 1])."""
    v = np.ldexp(mu, m)                        # exact: a power-of-two scaling
    lo = np.floor(v)
    return lo.astype(np.int64) + (v - lo >= 0.5)   # v - lo is exact


def _interp(u, samples, b, n):
    """Golden interpolation on u = R + 2^N (int64): S_i + rhu((S_{i+1} − S_i)·r, N+1−b)."""
    sh = n + 1 - b
    i = u >> sh
    s0 = samples[i]
    if sh == 0:
        return s0
    r = u & ((1 << sh) - 1)
    d = samples[i + 1] - s0
    return s0 + ((d * r + (1 << (sh - 1))) >> sh)


def _check_scale(scale):
    try:
        c = float(scale.center)
        s = float(scale.scale)
    except (AttributeError, TypeError, ValueError):
        raise TypeError(f"scale must have a numeric center and scale (golden.general.scaling."
                        f"Scale), not {scale!r}") from None
    if not math.isfinite(c) or not (math.isfinite(s) and s > 0 and math.frexp(s)[0] == 0.5):
        raise ValueError(f"scale must have a finite center and a power-of-two scale > 0, not "
                         f"center={c}, scale={s}")
    return scale


def table_plan(mf: MF, scale, *, n: int, m: int, bound: float | None = None) -> TablePlan:
    """Size and fill the table of the smooth MF ``mf`` on an input scaled by ``scale``.

    b is the smallest integer >= 1 at which the largest ``|μ·2^-M − μ_exact(x(R))|`` over every
    raw input R in [-2^N, 2^N - 1] is at most ``bound`` (μ from :func:`table_degree`, μ_exact
    from :func:`exact_mf` at x(R) = c + s·R·2^-N). At b = N + 1 the table holds every input
    and the error is the rounding of the samples alone; if even that exceeds the bound the
    bound is unreachable at this M and a ValueError says so.

    Parameters
    ----------
    mf : golden.general.MF
        A smooth kind (:data:`~golden.general.system.SMOOTH_KINDS`).
    scale : golden.general.scaling.Scale
        The input's scaling (``center``, ``scale``: x = c + s·u).
    n : int
        Input resolution N, in :data:`golden.spec.N_RANGE`.
    m : int
        Fractional bits M of the degree, in :data:`M_RANGE`.
    bound : float, optional
        The error bound, > 0; default 2^-N (1 LSB of μ at N bits).
    """
    if not isinstance(mf, MF):
        raise TypeError(f"mf must be a golden.general.MF, not {mf!r}")
    check_mf(mf)
    if mf.kind in PIECEWISE_KINDS:
        raise ValueError(f"MF {mf.name!r} of kind {mf.kind!r} is piecewise-linear: its degree "
                         f"is the ramps of docs/general.md §2, not a table (table kinds: "
                         f"{', '.join(SMOOTH_KINDS)})")
    n = check_int("n", n, *N_RANGE)
    m = check_int("m", m, *M_RANGE)
    _check_scale(scale)
    if bound is None:
        bound = math.ldexp(1.0, -n)
    if isinstance(bound, bool) or not isinstance(bound, (int, float, np.integer, np.floating)) \
            or not math.isfinite(float(bound)) or float(bound) <= 0:
        raise ValueError(f"bound must be a finite number > 0, not {bound!r}")
    bound = float(bound)

    raw = table_raw_grid(n)
    u = raw + (1 << n)
    exact = exact_mf(mf, _phys(scale, raw, n))
    for b in range(1, n + 2):
        step = 1 << (n + 1 - b)
        r_i = -(1 << n) + step * np.arange((1 << b) + 1, dtype=np.int64)
        mu_i = exact_mf(mf, _phys(scale, r_i, n))
        samples = _rhu_exact_scaled(mu_i, m)
        err = np.abs(np.ldexp(_interp(u, samples, b, n).astype(np.float64), -m) - exact)
        worst = float(err.max())
        if worst <= bound:
            return TablePlan(b=b, samples=tuple(int(s) for s in samples), bound=bound,
                             max_error=worst, m=m, n=n, kind=mf.kind, name=mf.name,
                             rms_error=float(np.sqrt(np.mean(np.square(err)))))
    raise ValueError(f"MF {mf.name!r}: the error bound {bound!r} is below the rounding of a "
                     f"full table at M = {m} bits (largest error {worst!r}); raise M or the "
                     f"bound")


def table_degree(raw, tp: TablePlan, *, n: int) -> np.ndarray:
    """The degree of a table MF at raw inputs ``raw`` (docs/numerics.md §2.1), int64
    ``[u(M+1).M]``.

    With u = R + 2^N, i = u >> (N+1−b), r = u mod 2^(N+1−b):
    ``μ = S_i + rhu((S_{i+1} − S_i)·r, N+1−b)`` (μ = S_i when b = N + 1).
    """
    if not isinstance(tp, TablePlan):
        raise TypeError(f"tp must be a golden.general.smooth.TablePlan, not {tp!r}")
    n = check_int("n", n, *N_RANGE)
    if n != tp.n:
        raise ValueError(f"n must be the table's resolution {tp.n}, not {n}")
    arr = np.asarray(raw)
    if arr.dtype.kind not in "iu":
        if arr.size and not np.all(np.equal(np.mod(arr, 1), 0)):
            raise TypeError(f"raw must hold integers, not {arr.dtype} values")
    arr = arr.astype(np.int64)
    lo, hi = -(1 << n), (1 << n) - 1
    if arr.size and (arr.min() < lo or arr.max() > hi):
        raise ValueError(f"raw inputs must be in [{lo}, {hi}], not [{arr.min()}, {arr.max()}]")
    samples = np.asarray(tp.samples, dtype=np.int64)
    return _interp(arr + (1 << n), samples, tp.b, n).astype(np.int64)
