"""Float64 reference of a Takagi-Sugeno system, in physical units, MATLAB semantics, and the
ideal quantiser.

Independent of the plan and of the fixed-point model: the MFs are the exact functions
(:func:`golden.general.smooth.exact_mf`, MATLAB's, for every kind), ``and`` is the system's
t-norm (min or product), ``or`` is max, ``not`` is 1 - mu, a weight multiplies the strength;
``wtaver`` is sum(w z) / sum(w), ``wtsum`` sum(w z); where no rule fires (sum(w) = 0) an output
is the middle of its declared range (MATLAB's evalfis; 0 for the paper's controller, whose
output is declared on [-1, 1]).

The operations, in this order (the closed loop's compiled float64 controller,
:func:`golden.loop_kernels.run_float`, repeats them to the bit): per rule the strength w_r
and z_r = ((a_0 x_0 + a_1 x_1) + ...) + c; per output ``num = sum(w z)`` and ``den = sum(w)``
over the rules that drive it, in rule order, each by numpy's pairwise sum of one contiguous row.

:func:`ideal_quantiser` is the accuracy target of docs/numerics.md §4 (paper §6.1): the
system at inputs already on the ports' grid (raw integers), evaluated exactly and rounded once
to the output's grid (:meth:`golden.general.scaling.Scale.to_raw`: half up, saturated). Float64
is exact enough except within a hair of a rounding tie: the samples whose scaled value lies
within :data:`TIE_WINDOW` of a tie are recomputed in exact rational arithmetic
(:func:`ideal_exact`; the inputs, the breakpoints and the coefficients are all exact
rationals) when every MF is piecewise linear, so the result is the exact rounding of the
exact value. A system with smooth MFs has no exact value; its ideal quantiser is the float64
one.

:class:`FloatFuzzyPI` is the Fuzzy-PI controller of docs/spec.md §2 in float64 around such a
system (no quantisation of the gains, the signals or the limits).
"""

from __future__ import annotations

import functools
from fractions import Fraction

import numpy as np

from .scaling import input_scale, output_scales
from .smooth import exact_mf
from .system import FuzzySystem, MF

__all__ = ["TIE_WINDOW", "evaluate_float", "mf_degree", "rule_strengths", "ideal_quantiser",
           "ideal_exact", "FloatFuzzyPI"]

#: Distance (in LSBs of the output) from a rounding tie below which :func:`ideal_quantiser`
#: recomputes a sample exactly. A bound of the float64 error of the scaled output for the
#: supported systems is about 1e-6 LSB (|z| < 3, N <= 20, at most 256 rules, each sum term
#: carrying a few roundings of 2^-53); the window is a hundred times larger.
TIE_WINDOW = 1e-4


def mf_degree(mf: MF, x) -> np.ndarray:
    """The exact degree of ``mf`` at physical ``x`` (float64): MATLAB's function,
    :func:`golden.general.smooth.exact_mf`."""
    return np.asarray(exact_mf(mf, np.asarray(x, dtype=np.float64)), dtype=np.float64)


@functools.lru_cache(maxsize=256)
def _tables(system: FuzzySystem):
    """Per output: the indices of its rules and their coefficients, shape (k + 1, rules)."""
    out = []
    for o in range(len(system.outputs)):
        rules = system.rules_of(o)
        coef = np.array([system.rules[r].consequents[o] for r in rules],
                        dtype=np.float64).reshape(len(rules), system.k + 1).T.copy()
        out.append((np.array(rules, dtype=np.int64), coef))
    return tuple(out)


def _strengths(system, x) -> np.ndarray:
    mus = [[mf_degree(mf, x[:, i]) for mf in inp.mfs] for i, inp in enumerate(system.inputs)]
    out = np.empty((x.shape[0], len(system.rules)))
    for r, rule in enumerate(system.rules):
        terms = [1.0 - mus[i][a] if rule.negated[i] else mus[i][a]
                 for i, a in enumerate(rule.antecedents) if a is not None]
        if not terms:
            s = np.ones(x.shape[0])
        elif rule.connective == "or":
            s = np.maximum.reduce(terms)
        elif system.tnorm == "min":
            s = np.minimum.reduce(terms)
        else:
            s = terms[0]
            for tj in terms[1:]:
                s = s * tj
        out[:, r] = s * rule.weight
    return out


def rule_strengths(system: FuzzySystem, x) -> np.ndarray:
    """Weighted strengths w_r·s_r, float64 (samples, rules), for physical inputs x."""
    return _strengths(system, _inputs(system, x))


def _inputs(system, x) -> np.ndarray:
    x = np.asarray(x, dtype=np.float64)
    if x.ndim == 1 and system.k == 1:
        x = x.reshape(-1, 1)
    if x.ndim != 2 or x.shape[1] != system.k:
        raise ValueError(f"x must have shape (samples, {system.k}), not {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError("x must be finite")
    return x


def _num_den(system, x):
    """Per output (num, den), float64 (samples,) each."""
    w = _strengths(system, x)
    res = []
    for rules, coef in _tables(system):
        wo = np.ascontiguousarray(w[:, rules])
        z = coef[0] * x[:, :1]
        for i in range(1, system.k):
            z = z + coef[i] * x[:, i:i + 1]
        z = z + coef[system.k]
        res.append(((wo * z).sum(axis=1), wo.sum(axis=1)))
    return res


def _combine(system, o, num, den):
    outp = system.outputs[o]
    mid = (outp.lo + outp.hi) / 2
    if system.defuzz == "wtaver":
        safe = den != 0.0
        y = num / np.where(safe, den, 1.0)
    else:
        y = num
    return np.where(den == 0.0, mid, y)


def evaluate_float(system: FuzzySystem, x) -> np.ndarray:
    """The outputs (float64, samples x outputs, physical units) at physical inputs ``x``
    (samples x k)."""
    if not isinstance(system, FuzzySystem):
        raise TypeError(f"evaluate_float needs a FuzzySystem, not {system!r}")
    x = _inputs(system, x)
    out = np.empty((x.shape[0], len(system.outputs)))
    for o, (num, den) in enumerate(_num_den(system, x)):
        out[:, o] = _combine(system, o, num, den)
    return out


@functools.lru_cache(maxsize=256)
def _scales(system):
    return tuple(input_scale(i, system.n) for i in system.inputs), output_scales(system)


def _raw_inputs(system, raw) -> np.ndarray:
    arr = np.asarray(raw)
    if arr.dtype == object:
        arr = arr.astype(np.int64)
    if not np.issubdtype(arr.dtype, np.integer):
        raise TypeError(f"raw must hold integers (raw input port values), not {arr.dtype}")
    if arr.ndim == 1 and system.k == 1:
        arr = arr.reshape(-1, 1)
    if arr.ndim != 2 or arr.shape[1] != system.k:
        raise ValueError(f"raw must have shape (samples, {system.k}), not {arr.shape}")
    lo, hi = -(1 << system.n), (1 << system.n) - 1
    if arr.size and (arr.min() < lo or arr.max() > hi):
        raise ValueError(f"raw inputs must be integers in [{lo}, {hi}] (N = {system.n})")
    return arr.astype(np.int64)


def ideal_quantiser(system: FuzzySystem, raw) -> np.ndarray:
    """The ideal quantiser: the system at the raw inputs, rounded once to each output's grid.

    The physical inputs are the ports' values of ``raw`` (``Scale.to_phys``, exact); the
    system is the one given (its real breakpoints and coefficients, not their quantised
    hardware values); each output is rounded half up once to its port's raw grid and
    saturated to [-2^N, 2^N - 1] (``Scale.to_raw``). Samples within :data:`TIE_WINDOW` LSB of a
    rounding tie are recomputed exactly (:func:`ideal_exact`) when the system is piecewise
    linear.

    Parameters
    ----------
    system : FuzzySystem
    raw : array_like of int, shape (samples, k)
        Raw input port values in [-2^N, 2^N - 1].

    Returns
    -------
    numpy.ndarray
        int64 raw outputs, shape (samples, outputs).
    """
    if not isinstance(system, FuzzySystem):
        raise TypeError(f"ideal_quantiser needs a FuzzySystem, not {system!r}")
    raw = _raw_inputs(system, raw)
    n = system.n
    ins, outs = _scales(system)
    x = np.column_stack([s.to_phys(raw[:, i], n) for i, s in enumerate(ins)]) \
        if raw.shape[0] else np.zeros((0, system.k))
    exact = all(m.piecewise for i in system.inputs for m in i.mfs)
    res = np.empty((raw.shape[0], len(system.outputs)), dtype=np.int64)
    for o, (num, den) in enumerate(_num_den(system, x)):
        v = _combine(system, o, num, den)
        sc = outs[o]
        res[:, o] = sc.to_raw(v, n)
        if exact:
            s = np.ldexp(v - sc.center, n - sc.exponent) + 0.5
            near = np.flatnonzero((np.abs(s - np.round(s)) < TIE_WINDOW) & (den != 0.0))
            for j in near:
                res[j, o] = ideal_exact(system, raw[j])[o]
    return res


def _exact_mu(mf: MF, x: Fraction) -> Fraction:
    p = [Fraction(v) for v in mf.params]

    def rise(lo, hi):
        return Fraction(int(x >= lo)) if hi == lo else min(max((x - lo) / (hi - lo), 0), 1)

    def fall(lo, hi):
        return Fraction(int(x <= hi)) if hi == lo else min(max((hi - x) / (hi - lo), 0), 1)

    if mf.kind == "rt":
        return fall(p[0], p[1])
    if mf.kind == "lt":
        return rise(p[0], p[1])
    if mf.kind == "tri":
        return min(rise(p[0], p[1]), fall(p[1], p[2]))
    return min(rise(p[0], p[1]), fall(p[2], p[3]))


def ideal_exact(system: FuzzySystem, raw) -> tuple:
    """The ideal quantiser at one point, entirely in exact rational arithmetic (piecewise-linear
    systems only).

    Slow (pure Python); :func:`ideal_quantiser` uses it near rounding ties, the tests use it to
    check the float64 path.

    Parameters
    ----------
    system : FuzzySystem
        A system whose MFs are all piecewise linear.
    raw : sequence of int
        One raw value per input.

    Returns
    -------
    tuple of int
        One raw output per output: the exact value rounded half up to its grid and saturated to
        [-2^N, 2^N - 1]; the middle of the declared range where no rule fires.
    """
    if not all(m.piecewise for i in system.inputs for m in i.mfs):
        raise ValueError("ideal_exact needs a piecewise-linear system (smooth MFs have no exact "
                         "rational value)")
    n = system.n
    ins, outs = _scales(system)
    x = [Fraction(s.center) + Fraction(s.scale) * Fraction(int(r), 1 << n)
         for s, r in zip(ins, raw)]
    mus = [[_exact_mu(m, x[i]) for m in inp.mfs] for i, inp in enumerate(system.inputs)]
    w = []
    for rule in system.rules:
        terms = [1 - mus[i][a] if rule.negated[i] else mus[i][a]
                 for i, a in enumerate(rule.antecedents) if a is not None]
        if not terms:
            s = Fraction(1)
        elif rule.connective == "or":
            s = max(terms)
        elif system.tnorm == "min":
            s = min(terms)
        else:
            s = Fraction(1)
            for tj in terms:
                s *= tj
        w.append(s * Fraction(rule.weight))
    res = []
    for o, outp in enumerate(system.outputs):
        num = den = Fraction(0)
        for r in system.rules_of(o):
            if w[r]:
                cons = system.rules[r].consequents[o]
                z = sum((Fraction(a) * xi for a, xi in zip(cons, x)), Fraction(cons[-1]))
                num += w[r] * z
                den += w[r]
        if den == 0:
            v = (Fraction(outp.lo) + Fraction(outp.hi)) / 2
        else:
            v = num / den if system.defuzz == "wtaver" else num
        sc = outs[o]
        scaled = (v - Fraction(sc.center)) / Fraction(sc.scale) * (1 << n) + Fraction(1, 2)
        q = scaled.numerator // scaled.denominator
        res.append(max(-(1 << n), min((1 << n) - 1, q)))
    return tuple(res)


class FloatFuzzyPI:
    """Float64 Fuzzy-PI controller (docs/spec.md §2, paper §3) around a two-input system,
    vectorised over a batch of joints.

    Per sample, for every joint j::

        e     = ysp - y
        ed    = e - e_prev
        x0    = clip(Kp ed, -1, 1)
        x1    = clip(Ki e,  -1, 1)
        vd    = evaluate_float(system, (x0, x1))
        v     = vd + r_prev
        r     = clip(v, vmin, vmax)

    Choices: the gains, the limits and every signal are float64, none is quantised; x0, x1 are
    clipped to the closed interval [-1, 1] (the hardware's [sV.N] stops at 1 - 2^-N, a
    distinction without meaning in float64); the accumulator holds the clipped r, as in the
    hardware (docs/spec.md §2); e_prev and r_prev start at 0. Each joint has its own system
    (its ``fuzzypi`` gives kp, ki, vmin, vmax); joints whose systems are equal are evaluated
    together. The state advances on every call of :meth:`step`.

    Parameters
    ----------
    system : FuzzySystem or sequence of FuzzySystem
        One system shared by every joint (then ``joints`` gives their number), or one per
        joint; each with two inputs and a ``fuzzypi`` table.
    joints : int, optional
        Number of joints when ``system`` is a single system (default 1).
    """

    def __init__(self, *, system, joints=None):
        if isinstance(system, FuzzySystem):
            if joints is None:
                joints = 1
            if isinstance(joints, bool) or not isinstance(joints, (int, np.integer)) \
                    or joints < 1:
                raise ValueError(f"joints must be a positive integer, not {joints!r}")
            systems = (system,) * int(joints)
        else:
            try:
                systems = tuple(system)
            except TypeError:
                raise TypeError(f"system must be a FuzzySystem or a sequence of them, "
                                f"not {system!r}") from None
            if not systems:
                raise ValueError("system must hold at least one FuzzySystem")
            if joints is not None and joints != len(systems):
                raise ValueError(f"joints must equal the number of systems ({len(systems)}), "
                                 f"not {joints!r}")
        for j, s in enumerate(systems):
            if not isinstance(s, FuzzySystem):
                raise TypeError(f"system[{j}] must be a FuzzySystem, not {s!r}")
            if s.k != 2 or s.fuzzypi is None:
                raise ValueError(f"system[{j}] must have two inputs and a fuzzypi table")
        self._systems = systems
        for key in ("kp", "ki", "vmin", "vmax"):
            setattr(self, "_" + key, np.array([float(s.fuzzypi[key]) for s in systems]))
        groups = {}
        for j, s in enumerate(systems):
            groups.setdefault(s, []).append(j)
        self._groups = [(s, np.array(idx)) for s, idx in groups.items()]
        self.reset()

    @property
    def systems(self) -> tuple:
        """The system of every joint."""
        return self._systems

    @property
    def joints(self) -> int:
        """Number of joints in the batch."""
        return len(self._systems)

    kp = property(lambda self: self._kp.copy(), doc="Kp per joint (float64).")
    ki = property(lambda self: self._ki.copy(), doc="Ki per joint (float64).")
    vmin = property(lambda self: self._vmin.copy(), doc="Lower actuator limit per joint.")
    vmax = property(lambda self: self._vmax.copy(), doc="Upper actuator limit per joint.")
    e_prev = property(lambda self: self._e_prev.copy(), doc="e of the previous sample.")
    r_prev = property(lambda self: self._r_prev.copy(), doc="r of the previous sample.")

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
        """Advance one sample; ``ysp``, ``y`` scalars or one value per joint. Returns
        ``"e", "ed", "x0", "x1", "vd", "v", "r"``, each of shape (joints,)."""
        ysp = self._joint_vector("ysp", ysp)
        y = self._joint_vector("y", y)
        e = ysp - y
        ed = e - self._e_prev
        x0 = np.minimum(np.maximum(self._kp * ed, -1.0), 1.0)
        x1 = np.minimum(np.maximum(self._ki * e, -1.0), 1.0)
        vd = np.empty(self.joints)
        for system, idx in self._groups:
            vd[idx] = evaluate_float(system, np.column_stack([x0[idx], x1[idx]]))[:, 0]
        v = vd + self._r_prev
        r = np.minimum(np.maximum(v, self._vmin), self._vmax)
        self._e_prev = e
        self._r_prev = r
        return {"e": e, "ed": ed, "x0": x0, "x1": x1, "vd": vd, "v": v, "r": r}

    def run(self, ysp, y):
        """The :meth:`step` outputs of a whole sequence (open loop: ``ysp``, ``y`` of shape
        (samples, joints) given), each stacked to (samples, joints)."""
        ysp = np.asarray(ysp, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        if ysp.ndim != 2 or ysp.shape[1] != self.joints or y.shape != ysp.shape:
            raise ValueError(f"ysp and y must both have shape (samples, {self.joints}), not "
                             f"{ysp.shape} and {y.shape}")
        keys = ("e", "ed", "x0", "x1", "vd", "v", "r")
        steps = [self.step(ysp[i], y[i]) for i in range(ysp.shape[0])]
        if not steps:
            return {k: np.zeros((0, self.joints)) for k in keys}
        return {k: np.stack([s[k] for s in steps]) for k in keys}
