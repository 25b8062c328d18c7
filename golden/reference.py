"""Float64 reference of the TS-FIM and the Fuzzy-PI controller, and the ideal quantiser.

Three models without any of the hardware's fixed-point arithmetic:

- :func:`reference_tsfim`: the TS-FIM of docs/spec.md §3 in float64 on exact (unquantised) inputs, with the
  spec's real breakpoints and coefficients. This is the reference of the MSE test (docs/spec.md §4).
- :func:`ideal_quantiser`: the same TS-FIM on inputs already quantised to ``[sV.N]`` (x = X 2^-N),
  evaluated exactly and rounded once to ``[sV.N]``. It is the accuracy target of docs/spec.md §4: the best
  any hardware with ``[sV.N]`` inputs and output can do.
- :class:`FloatFuzzyPI`: the Fuzzy-PI controller of docs/spec.md §2 in float64 (no quantisation of the
  gains, the signals or the limits), vectorised over a batch of joints.

The TS-FIM computed by all three (docs/spec.md §3, paper eq. (7))::

    mu_RT(x; c, d)    = clip((d - x) / (d - c), 0, 1)
    mu_LT(x; e, f)    = clip((x - e) / (f - e), 0, 1)
    mu_T(x; a, m, b)  = mu_LT(x; a, m) if x < m else mu_RT(x; m, b)
    o_g               = min(mu0_l(x0), mu1_k(x1)),   g = l F1 + k
    vd                = sum_g o_g (A_g x0 + B_g x1 + C_g) / sum_g o_g,   0 where sum_g o_g = 0

Numerical choices of :func:`ideal_quantiser` (documented here, see its docstring): the value is
computed in float64 and rounded half up, ``floor(v 2^N + 1/2)``, then saturated to
``[-2^N, 2^N - 1]``. Float64 is exact enough everywhere except within a hair of a rounding tie;
the samples whose ``v 2^N + 1/2`` lies within ``TIE_WINDOW`` of an integer are recomputed with
exact rational arithmetic (:class:`fractions.Fraction`: the inputs, the breakpoints and the float64
coefficients are all exact rationals), so the result is the exact rounding of the exact value.
"""

from __future__ import annotations

import functools
from fractions import Fraction

import numpy as np

from .spec import ControllerSpec

__all__ = ["TIE_WINDOW", "mf_degrees", "reference_tsfim", "ideal_quantiser", "ideal_exact",
           "FloatFuzzyPI"]

#: Distance (in LSBs of the output) from a rounding tie below which :func:`ideal_quantiser`
#: recomputes a sample exactly. A bound of the float64 error of v 2^N for every supported spec is
#: about 1e-6 LSB (|z| < 3, N <= 20, at most 256 rules, each sum term carrying a few roundings
#: of 2^-53); the window is a hundred times larger.
TIE_WINDOW = 1e-4


def _check_spec(spec):
    if not isinstance(spec, ControllerSpec):
        raise TypeError(f"spec must be a ControllerSpec, not {spec!r}")


class _MFTable:
    """The membership functions of one input as arrays, for a vectorised evaluation.

    Every MF is written as a rise (a, m) below its split m and a fall (m, b) from m; a right
    trapezoid has no rise (1 below m = c), a left trapezoid no fall (1 from m = f).
    """

    def __init__(self, mfs):
        a, m, b, rise, fall = [], [], [], [], []
        for mf in mfs:
            p = mf.points
            if mf.kind == "rt":
                a.append(p[0] - 1.0), m.append(p[0]), b.append(p[1])
                rise.append(False), fall.append(True)
            elif mf.kind == "lt":
                a.append(p[0]), m.append(p[1]), b.append(p[1] + 1.0)
                rise.append(True), fall.append(False)
            else:
                a.append(p[0]), m.append(p[1]), b.append(p[2])
                rise.append(True), fall.append(True)
        self.a, self.m, self.b = (np.array(v, dtype=np.float64) for v in (a, m, b))
        self.rise, self.fall = np.array(rise), np.array(fall)
        self._wa, self._wb = self.m - self.a, self.b - self.m

    def evaluate(self, x):
        """Degrees, shape ``x.shape + (F,)``."""
        x = np.asarray(x, dtype=np.float64)[..., None]
        # min/max rather than np.clip: same values, much less overhead on small batches
        up = np.minimum(np.maximum((x - self.a) / self._wa, 0.0), 1.0)
        down = np.minimum(np.maximum((self.b - x) / self._wb, 0.0), 1.0)
        return np.where(x < self.m, np.where(self.rise, up, 1.0), np.where(self.fall, down, 1.0))


def mf_degrees(spec, x, *, input_index):
    """Exact float64 membership degrees of input ``input_index`` (0 or 1) at the points ``x``.

    Parameters
    ----------
    spec : ControllerSpec
        The controller.
    x : array_like of float
        Input values (any shape).
    input_index : int
        0 for x0, 1 for x1.

    Returns
    -------
    numpy.ndarray
        float64 array of shape ``x.shape + (F,)``, F the number of MFs of that input.
    """
    _check_spec(spec)
    if input_index not in (0, 1):
        raise ValueError(f"input_index must be 0 or 1, not {input_index!r}")
    return _MFTable(spec.mfs(input_index)).evaluate(x)


class _Evaluator:
    """The float64 weighted average of one spec, with its tables built once."""

    def __init__(self, spec):
        self.mu0 = _MFTable(spec.mfs0)
        self.mu1 = _MFTable(spec.mfs1)
        self.a, self.b, self.c = spec.coefficients()

    def __call__(self, x0, x1):
        """(num, den) of the weighted average; x0, x1 float arrays of the same shape."""
        mu0 = self.mu0.evaluate(x0)                            # (..., F0)
        mu1 = self.mu1.evaluate(x1)                            # (..., F1)
        o = np.minimum(mu0[..., :, None], mu1[..., None, :])   # (..., F0, F1)
        z = self.a * x0[..., None, None] + self.b * x1[..., None, None] + self.c
        return (o * z).sum(axis=(-2, -1)), o.sum(axis=(-2, -1))


@functools.lru_cache(maxsize=64)
def _evaluator(spec):
    return _Evaluator(spec)


def _tsfim_float(spec, x0, x1):
    """(num, den) of the weighted average in float64; x0, x1 broadcast float arrays."""
    return _evaluator(spec)(x0, x1)


def _ratio(num, den):
    """num / den where den > 0, else 0."""
    safe = den > 0.0
    return np.where(safe, num / np.where(safe, den, 1.0), 0.0)


def _broadcast_inputs(x0, x1):
    try:
        x0 = np.asarray(x0, dtype=np.float64)
        x1 = np.asarray(x1, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError("x0 and x1 must be arrays of real numbers") from None
    try:
        return np.broadcast_arrays(x0, x1)
    except ValueError:
        raise ValueError(f"x0 and x1 must have broadcastable shapes, not {x0.shape} and "
                         f"{x1.shape}") from None


def reference_tsfim(spec, x0, x1):
    """The float64 TS-FIM of ``spec`` at the exact points (x0, x1).

    Parameters
    ----------
    spec : ControllerSpec
        The controller (its real breakpoints and coefficients are used, nothing is quantised).
    x0, x1 : array_like of float
        Inputs, broadcast against each other.

    Returns
    -------
    numpy.ndarray
        float64 vd, the broadcast shape of the inputs; 0 where the rule strengths sum to 0.
    """
    _check_spec(spec)
    x0, x1 = _broadcast_inputs(x0, x1)
    return _ratio(*_tsfim_float(spec, x0, x1))


def _raw_inputs(spec, x0_int, x1_int):
    arrays = []
    for name, v in (("x0_int", x0_int), ("x1_int", x1_int)):
        arr = np.asarray(v)
        if arr.dtype == object:
            arr = arr.astype(np.int64)
        if not np.issubdtype(arr.dtype, np.integer):
            raise TypeError(f"{name} must hold integers (raw [sV.N] values), not {arr.dtype}")
        lo, hi = -(1 << spec.n), (1 << spec.n) - 1
        if arr.size and (arr.min() < lo or arr.max() > hi):
            raise ValueError(f"{name} must be raw [s{spec.n + 1}.{spec.n}] values in "
                             f"[{lo}, {hi}]")
        arrays.append(arr.astype(np.int64))
    try:
        return np.broadcast_arrays(*arrays)
    except ValueError:
        raise ValueError(f"x0_int and x1_int must have broadcastable shapes, not "
                         f"{arrays[0].shape} and {arrays[1].shape}") from None


@functools.lru_cache(maxsize=64)
def _exact_tables(spec):
    """The spec's breakpoints and coefficients as exact rationals."""
    mfs = tuple(tuple((mf.kind, tuple(Fraction(p) for p in mf.points)) for mf in spec.mfs(i))
                for i in (0, 1))
    coef = tuple(tuple(tuple(Fraction(v) for v in row) for row in getattr(spec, key))
                 for key in "abc")
    return mfs, coef


def _exact_mu(kind, p, x: Fraction) -> Fraction:
    if kind == "rt" or (kind == "tri" and x >= p[1]):
        c, d = p[-2:]
        v = (d - x) / (d - c)
    else:
        e, f = p[:2]
        v = (x - e) / (f - e)
    return min(max(v, Fraction(0)), Fraction(1))


def ideal_exact(spec, x0_int: int, x1_int: int) -> int:
    """The ideal quantiser at one point, entirely in exact rational arithmetic.

    Slow (pure Python); :func:`ideal_quantiser` uses it near rounding ties, the tests use it to
    check the float64 path.

    Parameters
    ----------
    spec : ControllerSpec
        The controller.
    x0_int, x1_int : int
        Raw ``[sV.N]`` inputs.

    Returns
    -------
    int
        Raw ``[sV.N]`` output: floor(v 2^N + 1/2) saturated to [-2^N, 2^N - 1]; 0 if the rule
        strengths sum to 0.
    """
    _check_spec(spec)
    n = spec.n
    x0 = Fraction(int(x0_int), 1 << n)
    x1 = Fraction(int(x1_int), 1 << n)
    (mfs0, mfs1), (a, b, c) = _exact_tables(spec)
    mu0 = [_exact_mu(kind, p, x0) for kind, p in mfs0]
    mu1 = [_exact_mu(kind, p, x1) for kind, p in mfs1]
    num = den = Fraction(0)
    for l in (j for j, m in enumerate(mu0) if m):          # rules with o_g = 0 add nothing
        for k in (j for j, m in enumerate(mu1) if m):
            o = min(mu0[l], mu1[k])
            num += o * (a[l][k] * x0 + b[l][k] * x1 + c[l][k])
            den += o
    if den == 0:
        return 0
    scaled = num / den * (1 << n) + Fraction(1, 2)
    q = scaled.numerator // scaled.denominator
    return max(-(1 << n), min((1 << n) - 1, q))


def ideal_quantiser(spec, x0_int, x1_int):
    """The ideal quantiser of docs/spec.md §4: exact TS-FIM on quantised inputs, rounded once.

    x = X 2^-N for the raw inputs X; the TS-FIM uses the spec's real breakpoints and coefficients
    (not their quantised hardware values); the output is rounded half up once,
    ``floor(v 2^N + 1/2)``, and saturated to ``[-2^N, 2^N - 1]``; 0 where the rule strengths sum
    to 0. Computed in float64; samples within ``TIE_WINDOW`` LSB of a rounding tie are recomputed
    exactly (:func:`ideal_exact`), so every sample is the exact rounding of the exact value.

    Parameters
    ----------
    spec : ControllerSpec
        The controller.
    x0_int, x1_int : array_like of int
        Raw ``[sV.N]`` inputs in [-2^N, 2^N - 1], broadcast against each other.

    Returns
    -------
    numpy.ndarray
        int64 raw ``[sV.N]`` outputs.
    """
    _check_spec(spec)
    X0, X1 = _raw_inputs(spec, x0_int, x1_int)
    n = spec.n
    scale = float(1 << n)
    x0 = X0.astype(np.float64) / scale        # exact: |X| <= 2^20
    x1 = X1.astype(np.float64) / scale
    num, den = _tsfim_float(spec, x0, x1)
    v = _ratio(num, den)
    s = v * scale + 0.5                        # exact scaling by a power of two, then + 1/2
    q = np.floor(s)
    near_tie = (np.abs(s - np.round(s)) < TIE_WINDOW) & (den > 0.0)
    out = np.clip(q, -scale, scale - 1.0).astype(np.int64)
    out = np.where(den > 0.0, out, 0).reshape(-1)
    flat0, flat1 = X0.reshape(-1), X1.reshape(-1)
    for i in np.flatnonzero(near_tie):
        out[i] = ideal_exact(spec, int(flat0[i]), int(flat1[i]))
    return out.reshape(X0.shape)


class FloatFuzzyPI:
    """Float64 Fuzzy-PI controller (docs/spec.md §2, paper §3), vectorised over a batch of joints.

    Per sample, for every joint j::

        e     = ysp - y
        ed    = e - e_prev
        x0    = clip(Kp ed, -1, 1)
        x1    = clip(Ki e,  -1, 1)
        vd    = reference_tsfim(x0, x1)
        v     = vd + r_prev
        r     = clip(v, vmin, vmax)

    Choices: the gains, the limits and every signal are float64, none is quantised; x0, x1 are
    clipped to the closed interval [-1, 1] (the hardware's [sV.N] stops at 1 - 2^-N, a
    distinction without meaning in float64); the accumulator holds the clipped r, as in the
    hardware (docs/spec.md §2); e_prev and r_prev start at 0. Each joint has its own spec (gains, limits,
    TS-FIM); joints whose TS-FIMs are equal are evaluated together. The state advances on every
    call of :meth:`step` (a float model has no invalid samples).

    Parameters
    ----------
    spec : ControllerSpec or sequence of ControllerSpec
        One spec shared by every joint (then ``joints`` gives their number), or one per joint.
    joints : int, optional
        Number of joints when ``spec`` is a single spec (default 1).

    Notes
    -----
    Latency: none (a model, r(n) is returned by the call that receives sample n). Cost: one
    vectorised float64 TS-FIM evaluation per distinct TS-FIM per step.
    """

    def __init__(self, *, spec, joints=None):
        if isinstance(spec, ControllerSpec):
            if joints is None:
                joints = 1
            if isinstance(joints, bool) or not isinstance(joints, (int, np.integer)) \
                    or joints < 1:
                raise ValueError(f"joints must be a positive integer, not {joints!r}")
            specs = (spec,) * int(joints)
        else:
            try:
                specs = tuple(spec)
            except TypeError:
                raise TypeError(f"spec must be a ControllerSpec or a sequence of them, "
                                f"not {spec!r}") from None
            if not specs:
                raise ValueError("spec must hold at least one ControllerSpec")
            for j, s in enumerate(specs):
                if not isinstance(s, ControllerSpec):
                    raise TypeError(f"spec[{j}] must be a ControllerSpec, not {s!r}")
            if joints is not None and joints != len(specs):
                raise ValueError(f"joints must equal the number of specs ({len(specs)}), "
                                 f"not {joints!r}")
        self._specs = specs
        self._kp = np.array([s.kp for s in specs])
        self._ki = np.array([s.ki for s in specs])
        self._vmin = np.array([s.vmin for s in specs])
        self._vmax = np.array([s.vmax for s in specs])
        groups = {}
        for j, s in enumerate(specs):
            groups.setdefault((s.mfs0, s.mfs1, s.a, s.b, s.c), []).append(j)
        self._groups = [(_Evaluator(specs[idx[0]]), np.array(idx)) for idx in groups.values()]
        self.reset()

    # -- read-only parameters -------------------------------------------------------------
    @property
    def specs(self):
        """The spec of every joint."""
        return self._specs

    @property
    def joints(self) -> int:
        """Number of joints in the batch."""
        return len(self._specs)

    @property
    def kp(self):
        """Kp per joint (float64, not quantised)."""
        return self._kp.copy()

    @property
    def ki(self):
        """Ki per joint (float64, not quantised)."""
        return self._ki.copy()

    @property
    def vmin(self):
        """Lower actuator limit per joint."""
        return self._vmin.copy()

    @property
    def vmax(self):
        """Upper actuator limit per joint."""
        return self._vmax.copy()

    @property
    def e_prev(self):
        """e of the previous sample, per joint."""
        return self._e_prev.copy()

    @property
    def r_prev(self):
        """r of the previous sample (the accumulator), per joint."""
        return self._r_prev.copy()

    # -- simulation -----------------------------------------------------------------------
    def reset(self):
        """Clear the state (e_prev = r_prev = 0)."""
        self._e_prev = np.zeros(self.joints)
        self._r_prev = np.zeros(self.joints)

    def _joint_vector(self, name, value):
        arr = np.asarray(value, dtype=np.float64)
        if arr.shape == ():
            arr = np.full(self.joints, float(arr))
        if arr.shape != (self.joints,):
            raise ValueError(f"{name} must be a scalar or hold one value per joint "
                             f"({self.joints}), not shape {arr.shape}")
        return arr

    def step(self, ysp, y):
        """Advance one sample.

        Parameters
        ----------
        ysp, y : float or array_like of float, shape (joints,)
            Set point and measurement (same unit as the spec's ymax).

        Returns
        -------
        dict of numpy.ndarray
            ``"e", "ed", "x0", "x1", "vd", "v", "r"``, each of shape (joints,).
        """
        ysp = self._joint_vector("ysp", ysp)
        y = self._joint_vector("y", y)
        e = ysp - y
        ed = e - self._e_prev
        x0 = np.minimum(np.maximum(self._kp * ed, -1.0), 1.0)
        x1 = np.minimum(np.maximum(self._ki * e, -1.0), 1.0)
        vd = np.empty(self.joints)
        for evaluate, idx in self._groups:
            vd[idx] = _ratio(*evaluate(x0[idx], x1[idx]))
        v = vd + self._r_prev
        r = np.minimum(np.maximum(v, self._vmin), self._vmax)
        self._e_prev = e
        self._r_prev = r
        return {"e": e, "ed": ed, "x0": x0, "x1": x1, "vd": vd, "v": v, "r": r}

    def run(self, ysp, y):
        """Run a whole sequence of samples (open loop: y is given, not simulated).

        Parameters
        ----------
        ysp, y : array_like of float, shape (samples, joints)
            Set points and measurements.

        Returns
        -------
        dict of numpy.ndarray
            The :meth:`step` outputs stacked, each of shape (samples, joints).
        """
        ysp = np.asarray(ysp, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        if ysp.ndim != 2 or ysp.shape[1] != self.joints or y.shape != ysp.shape:
            raise ValueError(f"ysp and y must both have shape (samples, {self.joints}), not "
                             f"{ysp.shape} and {y.shape}")
        steps = [self.step(ysp[i], y[i]) for i in range(ysp.shape[0])]
        keys = ("e", "ed", "x0", "x1", "vd", "v", "r")
        if not steps:
            return {k: np.zeros((0, self.joints)) for k in keys}
        return {k: np.stack([s[k] for s in steps]) for k in keys}
