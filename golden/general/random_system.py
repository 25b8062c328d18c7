"""Random general Takagi-Sugeno systems for fuzzing (:func:`random_system`).

Each draw is a valid :class:`~golden.general.system.FuzzySystem` that the v2 loader accepts
(``loads_system(to_toml(s)) == s``): physical input ranges of every shape (symmetric,
[0, a], not symmetric, far from 0, not dyadic), piecewise MFs whose breakpoints are on the 2^-T
grid after the scaling rule of docs/numerics.md §1 (drawn in scaled units and mapped back, so
they are exact), rt/lt/tri/trap with occasional vertical edges, inputs without MFs, full grids
or sparse rule lists with don't-cares, negations, OR and weights (dyadic and not), ``min`` or
``prod``, 1..3 outputs with constant and linear consequents (some exact in scaled units, some
not), ``wtaver`` or ``wtsum``. The same seed gives the same system.

:func:`random_grid_system` and :func:`random_active_grid_system` draw the paper's machine
shape (:func:`golden.general.system.grid_system`: two inputs on [-1, 1], the full grid of
rules, coefficients in (-1, 1)), the second one meeting the active-rule precondition.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from ..spec import N_RANGE, PAPER_PI, T_RANGE
from .spec_toml import rule_scale     # golden.general.scaling's rule, as fractions
from .system import DEFUZZ, K_RANGE, MF, TNORMS, FuzzySystem, Input, Output, Rule, grid_system

__all__ = ["random_system", "random_grid_system", "random_active_grid_system", "DEFAULT_N",
           "DEFAULT_T", "DEFAULT_K"]

#: Ranges drawn from when n, t, k are not given (inclusive).
DEFAULT_N = (6, 14)
DEFAULT_T = (3, 8)
DEFAULT_K = (1, 4)

_INPUT_NAMES = ("speed", "angle", "temp", "level", "err", "derr", "pos", "load", "flow",
                "x_a", "x_b", "x_c")
_OUTPUT_NAMES = ("u", "force", "valve", "tip", "torque", "heat")


def _choice(rng, seq):
    return seq[int(rng.integers(len(seq)))]


def _range(rng):
    """A physical range [lo, hi] of one of several shapes."""
    style = int(rng.integers(6))
    if style == 0:          # symmetric
        a = _choice(rng, (0.5, 1.0, 2.0, 3.0, 5.0, 10.0, 90.0))
        return -a, a
    if style == 1:          # [0, a]
        return 0.0, _choice(rng, (1.0, 5.0, 10.0, 6.283185307179586, 30.0, 100.0))
    if style == 2:          # not symmetric, around 0
        lo = -float(rng.integers(1, 8))
        return lo, lo + float(rng.integers(2, 16))
    if style == 3:          # far from 0
        lo = float(_choice(rng, (100.0, -120.0, 20.0, 1000.0)))
        return lo, lo + float(_choice(rng, (20.0, 5.0, 64.0, 3.0)))
    if style == 4:          # small, fractional
        lo = float(rng.integers(-16, 16)) / 16
        return lo, lo + float(_choice(rng, (0.25, 0.375, 0.1, 1.5)))
    lo = round(float(rng.uniform(-10, 10)), 3)       # arbitrary decimals
    return lo, round(lo + float(rng.uniform(0.5, 20)), 3)


def _mfs(rng, lo, hi, t, c, s, count):
    """``count`` MFs whose breakpoints are grid points P·2^-T in scaled units."""
    ulo = math.ceil((Fraction(lo) - c) / s * (1 << t))
    uhi = math.floor((Fraction(hi) - c) / s * (1 << t))
    limit = (1 << (2 * t)) - 1
    pts = np.arange(ulo, uhi + 1)
    count = min(count, len(pts))
    centres = sorted(int(v) for v in rng.choice(pts, size=count, replace=False))
    step = max(1, (uhi - ulo) // max(2, 2 * count))

    def phys(p):
        p = max(-limit, min(limit, int(p)))
        return float(c + s * Fraction(p, 1 << t))

    def pick(a, b):         # a grid point in [a, b]
        return int(rng.integers(min(a, b), max(a, b) + 1))

    out = []
    for j, m in enumerate(centres):
        left = centres[j - 1] if j > 0 else m - step * int(rng.integers(1, 4))
        right = centres[j + 1] if j + 1 < count else m + step * int(rng.integers(1, 4))
        if j > 0 and rng.random() < 0.2:                # a foot reaching further out
            left = pick(centres[j - 2] if j > 1 else ulo - step, left)
        if j + 1 < count and rng.random() < 0.2:
            right = pick(right, centres[j + 2] if j + 2 < count else uhi + step)
        r = rng.random()
        if count > 1 and j == 0 and r < 0.6:
            kind, p = "rt", (m, right)
        elif count > 1 and j == count - 1 and r < 0.6:
            kind, p = "lt", (left, m)
        elif r < 0.75:
            kind = "tri"
            if rng.random() < 0.1:
                p = (m, m, right)                        # vertical left edge
            elif rng.random() < 0.1:
                p = (left, m, m)                         # vertical right edge
            else:
                p = (left, m, right)
        else:
            kind = "trap"
            top = pick(m, (m + right) // 2)
            a, d = left, right
            if rng.random() < 0.15:
                a = m                                    # vertical edges
            if rng.random() < 0.15:
                d = top
            p = (a, m, top, d)
        params = tuple(phys(v) for v in p)
        if kind in ("rt", "lt") and params[0] == params[1] \
                or kind in ("tri", "trap") and params[0] == params[-1]:
            kind, params = "tri", (phys(m - 1), phys(m), phys(m + 1))
        out.append(MF(name=f"m{j}", kind=kind, params=params))
    return tuple(out)


def _smooth_mf(rng, mf: MF) -> MF:
    """A smooth MF of a random kind in about the place and width of piecewise ``mf``."""
    p = mf.params
    m = p[len(p) // 2] if mf.kind != "trap" else (p[1] + p[2]) / 2
    w = max(p[-1] - p[0], 1e-3)
    kind = _choice(rng, ("gauss", "gauss2", "gbell", "sig", "dsig", "psig", "z", "s", "pi"))
    a = 4.0 / w * (1 if rng.random() < 0.5 else -1)
    params = {
        "gauss": (w / 2, m), "gauss2": (w / 3, m - w / 4, w / 3, m + w / 4),
        "gbell": (w / 2, float(_choice(rng, (1.0, 2.0, 3.0))), m), "sig": (a, m),
        "dsig": (abs(a), m - w / 2, abs(a), m + w / 2),
        "psig": (abs(a), m - w / 2, -abs(a), m + w / 2),
        "z": (m - w / 2, m + w / 2), "s": (m - w / 2, m + w / 2),
        "pi": (m - w, m - w / 4, m + w / 4, m + w),
    }[kind]
    return MF(name=mf.name, kind=kind, params=tuple(round(float(v), 6) for v in params))


def _weight(rng, exact=False):
    r = rng.random()
    if r < 0.7:
        return 1.0
    if r < 0.85 or exact:
        q = int(rng.integers(1, 5))
        return float(rng.integers(1, 1 << q)) / (1 << q)       # dyadic, < 1
    return round(float(rng.uniform(0.05, 0.999)), 4)            # not dyadic


def _value(rng, lo, hi, exact_step):
    v = float(rng.uniform(lo, hi))
    if exact_step is not None:
        v = round(v / exact_step) * exact_step
    return v


def random_system(seed: int, *, k: int | None = None, outputs: int | None = None,
                  n: int | None = None, t: int | None = None, sparse: bool | None = None,
                  tnorm: str | None = None, defuzz: str | None = None,
                  max_mfs: int = 5, max_rules: int = 24, smooth: float = 0.0,
                  exact: bool = False) -> FuzzySystem:
    """A random valid general system, the same for the same arguments.

    ``k`` inputs (default 1..4), ``outputs`` (default 1..3, mostly 1), ``n`` and ``t``
    (default :data:`DEFAULT_N`, :data:`DEFAULT_T`), ``sparse`` (False: the full grid of the
    inputs that have MFs; True: a rule list of up to ``max_rules`` rules with don't-cares,
    negations, OR; default either), ``tnorm`` and ``defuzz`` (default either). Up to
    ``max_mfs`` MFs per input (a full grid is kept to at most ``max_rules`` rules).
    ``smooth``: the probability that an MF is a smooth kind (gauss ... pi, MATLAB's
    parameters, as imported files have them; default 0, piecewise only). One input in ten has an explicit
    ``center``/``scale`` (the rule's centre, twice its scale).
    ``exact``: every weight dyadic (a multiple of 2^-4) and every consequent's A' and C'
    (docs/numerics.md §4) a multiple of 2^-8 at the declared output's scale, so exact after
    scaling unless the output's scale grows far (by default about half the consequents are
    drawn on that grid, without C' exact).
    """
    rng = np.random.default_rng([0x5EED, int(seed)])
    k = int(rng.integers(DEFAULT_K[0], DEFAULT_K[1] + 1)) if k is None else int(k)
    if not K_RANGE[0] <= k <= K_RANGE[1]:
        raise ValueError(f"k must be in [{K_RANGE[0]}, {K_RANGE[1]}], not {k}")
    if outputs is None:
        outputs = int(_choice(rng, (1, 1, 1, 2, 2, 3)))
    if not 1 <= outputs <= len(_OUTPUT_NAMES):
        raise ValueError(f"outputs must be in [1, {len(_OUTPUT_NAMES)}], not {outputs}")
    n = int(rng.integers(DEFAULT_N[0], DEFAULT_N[1] + 1)) if n is None else int(n)
    t = int(rng.integers(DEFAULT_T[0], DEFAULT_T[1] + 1)) if t is None else int(t)
    if not N_RANGE[0] <= n <= N_RANGE[1]:
        raise ValueError(f"n must be in [{N_RANGE[0]}, {N_RANGE[1]}], not {n}")
    if not T_RANGE[0] <= t <= T_RANGE[1]:
        raise ValueError(f"t must be in [{T_RANGE[0]}, {T_RANGE[1]}], not {t}")
    sparse = bool(rng.random() < 0.6) if sparse is None else bool(sparse)
    tnorm = _choice(rng, TNORMS) if tnorm is None else tnorm
    defuzz = (_choice(rng, DEFUZZ + ("wtaver",)) if defuzz is None else defuzz)

    names = [str(v) for v in rng.permutation(np.array(_INPUT_NAMES))[:k]]
    # how many MFs each input gets; one input at least has some
    counts = [0 if (k > 1 and rng.random() < 0.2) else int(rng.integers(1, max_mfs + 1))
              for _ in range(k)]
    if not any(counts):
        counts[int(rng.integers(k))] = int(rng.integers(1, max_mfs + 1))
    if not sparse:
        while math.prod(c for c in counts if c) > max_rules:
            j = int(np.argmax(counts))
            counts[j] -= 1
    inputs, scales, centers = [], [], []
    for i in range(k):
        lo, hi = _range(rng)
        c, s = rule_scale(lo, hi)
        center = scale = None
        if rng.random() < 0.1:              # the override path: a coarser explicit scale
            center, scale = float(c), float(2 * s)
            s = 2 * s
        mfs = _mfs(rng, lo, hi, t, c, s, counts[i])
        if smooth > 0:
            mfs = tuple(_smooth_mf(rng, m) if rng.random() < smooth else m for m in mfs)
        inputs.append(Input(name=names[i], lo=lo, hi=hi, mfs=mfs, center=center, scale=scale))
        scales.append(s)
        centers.append(c)
    outs, oscales = [], []
    for o in range(outputs):
        lo, hi = _range(rng)
        outs.append(Output(name=_OUTPUT_NAMES[o], lo=lo, hi=hi))
        oscales.append(rule_scale(lo, hi)[1])

    with_mfs = [i for i in range(k) if inputs[i].mfs]
    antecedents = []
    if not sparse:
        for flat in range(math.prod(len(inputs[i].mfs) for i in with_mfs)):
            idx = [None] * k
            for i in reversed(with_mfs):
                flat, idx[i] = divmod(flat, len(inputs[i].mfs))
            antecedents.append((tuple(idx), (False,) * k, "and", 1.0))
    else:
        for _ in range(int(rng.integers(1, max_rules + 1))):
            idx, neg = [None] * k, [False] * k
            for i in with_mfs:
                if rng.random() < 0.7:
                    idx[i] = int(rng.integers(len(inputs[i].mfs)))
                    neg[i] = bool(rng.random() < 0.1)
            conn = "or" if rng.random() < 0.15 else "and"
            antecedents.append((tuple(idx), tuple(neg), conn, _weight(rng, exact)))

    rules = []
    for r, (idx, neg, conn, w) in enumerate(antecedents):
        cons = []
        for o, out in enumerate(outs):
            if outputs > 1 and rng.random() < 0.15:
                cons.append(None)
                continue
            span = out.hi - out.lo
            on_grid = exact or rng.random() < 0.5    # constants exact in scaled units
            step_c = float(oscales[o]) / 256 if on_grid else None
            if rng.random() < 0.4:               # constant
                cons.append((0.0,) * k + (_value(rng, out.lo, out.hi, step_c),))
                continue
            coef = []
            for i, inp in enumerate(inputs):
                if rng.random() < 0.3:
                    coef.append(0.0)
                    continue
                bound = 0.5 * span / (inp.hi - inp.lo) / k
                step = float(oscales[o] / scales[i]) / 256 if on_grid else None
                coef.append(_value(rng, -bound, bound, step))
            mid = sum(a * (inp.lo + inp.hi) / 2 for a, inp in zip(coef, inputs))
            const = _value(rng, out.lo + span / 4, out.hi - span / 4, step_c) - mid
            if exact:       # C' = (c + sum a_i c_i - c_y)/s_y on the grid too
                cpart = sum(a * float(ci) for a, ci in zip(coef, centers))
                const = round((const + cpart) / step_c) * step_c - cpart
            elif on_grid:
                const = round(const / step_c) * step_c
            cons.append(tuple(coef) + (const,))
        if all(c is None for c in cons):
            o = int(rng.integers(outputs))
            step_c = float(oscales[o]) / 256 if exact else None
            cons[o] = (0.0,) * k + (_value(rng, outs[o].lo, outs[o].hi, step_c),)
        rules.append(Rule(antecedents=idx, consequents=tuple(cons), negated=neg,
                          connective=conn, weight=w))
    for o in range(outputs):                     # every output driven by some rule
        if all(r.consequents[o] is None for r in rules):
            r = rules[0]
            cons = list(r.consequents)
            cons[o] = (0.0,) * k + ((outs[o].lo + outs[o].hi) / 2,)
            rules[0] = Rule(antecedents=r.antecedents, consequents=tuple(cons),
                            negated=r.negated, connective=r.connective, weight=r.weight)
    system = FuzzySystem(n=n, t=t, inputs=tuple(inputs), outputs=tuple(outs),
                         rules=tuple(rules), tnorm=tnorm, defuzz=defuzz, name=f"random {seed}")
    if exact:
        system = _snap_consequents(system)
    return system


def _snap_consequents(system: FuzzySystem) -> FuzzySystem:
    """Round every A' and C' (docs/numerics.md §4) to N + 4 fractional bits at the outputs'
    final scales (which the consequents decide: repeat while the scales move)."""
    import dataclasses

    from .scaling import input_scale, output_scales

    ins = [input_scale(i, system.n) for i in system.inputs]
    bits = system.n + 4
    for _ in range(4):
        outs = output_scales(system)
        rules, changed = [], False
        for r in system.rules:
            cons = []
            for o, c in enumerate(r.consequents):
                if c is None:
                    cons.append(None)
                    continue
                sy, cy = Fraction(outs[o].scale), Fraction(outs[o].center)
                a = [Fraction(round(Fraction(v) * Fraction(i.scale) / sy * (1 << bits)),
                              1 << bits) * sy / Fraction(i.scale) for v, i in zip(c[:-1], ins)]
                shift = sum(ai * Fraction(i.center) for ai, i in zip(a, ins))
                cc = Fraction(round((Fraction(c[-1]) + shift - cy) / sy * (1 << bits)),
                              1 << bits) * sy + cy - shift
                new = tuple(float(v) for v in a) + (float(cc),)
                changed |= new != tuple(c)
                cons.append(new)
            rules.append(dataclasses.replace(r, consequents=tuple(cons)))
        system = dataclasses.replace(system, rules=tuple(rules))
        if not changed:
            break
    return system


def _random_partition(rng, f, t):
    """F membership functions on the 2^-T grid that cover [-1, 1] (no gaps)."""
    grid = np.arange(-(1 << t), (1 << t) + 1) / (1 << t)        # [-1, 1] on the T grid
    pts = np.sort(rng.choice(grid, size=f, replace=False))
    mfs = [MF("MF0", "rt", (pts[0], pts[1]))]
    for j in range(1, f - 1):
        # feet reach at least the neighbouring centres (so no gaps), sometimes further out
        lo_choices = grid[(grid <= pts[j - 1]) & (grid >= (pts[j - 2] if j >= 2 else -1.0))]
        hi_choices = grid[(grid >= pts[j + 1]) & (grid <= (pts[j + 2] if j + 2 < f else 1.0))]
        a = float(rng.choice(lo_choices))
        b = float(rng.choice(hi_choices))
        mfs.append(MF(f"MF{j}", "tri", (a, pts[j], b)))
    mfs.append(MF(f"MF{f - 1}", "lt", (pts[-2], pts[-1])))
    return tuple(mfs)


def random_grid_system(seed: int, *, n: int | None = None, t: int | None = None,
                       f_range=(2, 9)) -> FuzzySystem:
    """A random system of the paper's machine shape, reproducible from ``seed``.

    F0, F1 drawn from ``f_range``; breakpoints on the 2^-T grid covering [-1, 1]; coefficients
    uniform in (-1, 1); N and T drawn from the supported ranges (N 4..20, T 2..12) unless
    given; ``fuzzypi`` the paper's kp, ki, ymax, vmin, vmax.
    """
    rng = np.random.default_rng(seed)
    n = int(rng.integers(N_RANGE[0], N_RANGE[1] + 1)) if n is None else n
    if t is None:
        t = int(rng.integers(T_RANGE[0], T_RANGE[1] + 1))
    fmax = min(f_range[1], (1 << (t + 1)) + 1)      # the T grid on [-1, 1] has 2^(T+1)+1 points
    f0, f1 = (int(rng.integers(f_range[0], fmax + 1)) for _ in range(2))
    mfs0 = _random_partition(rng, f0, t)
    mfs1 = _random_partition(rng, f1, t)
    coef = [rng.uniform(-0.999, 0.999, size=(f0, f1)) for _ in range(3)]
    return grid_system(n=n, t=t, mfs0=mfs0, mfs1=mfs1, a=coef[0], b=coef[1], c=coef[2],
                       fuzzypi=dict(PAPER_PI))


def random_active_grid_system(seed: int, *, n: int | None = None, t: int | None = None,
                              f_range=(2, 9), gaps: bool = True) -> FuzzySystem:
    """A random system of the paper's machine shape that satisfies the active-rule
    precondition, reproducible from ``seed``.

    Each input is a partition on the 2^-T grid: sorted centres c_0 < ... < c_(F-1) (sometimes
    reaching beyond [-1, 1]), μRT falling to 0 by c_1, triangles inside (c_(j-1), c_(j+1)),
    μLT rising from c_(F-2) on; so at most two MFs meet anywhere. With ``gaps`` some feet stop
    short of the neighbouring centre. Coefficients: either a few shared (A, B) pairs
    (shift-add consequents) or independent values, C independent.
    """
    rng = np.random.default_rng(seed)
    n = int(rng.integers(N_RANGE[0], N_RANGE[1] + 1)) if n is None else n
    t = int(rng.integers(T_RANGE[0], T_RANGE[1] + 1)) if t is None else t
    scale = 1 << t
    reach = 1 + int(rng.integers(0, 2)) * max(1, scale // 4)    # sometimes beyond [-1, 1]
    grid = np.arange(-scale - reach + 1, scale + reach)
    fmax = min(f_range[1], len(grid))

    def partition():
        f = int(rng.integers(f_range[0], fmax + 1))
        c = np.sort(rng.choice(grid, size=f, replace=False)).tolist()

        def inner(lo, hi, edge):
            # a foot in [lo, hi] on the grid: the neighbouring centre, or short of it
            if gaps and rng.random() < 0.25 and hi - lo > 1:
                return int(rng.integers(lo + 1, hi))
            return lo if edge == "lo" else hi

        mfs = [MF("M0", "rt", (c[0] / scale, inner(c[0], c[1], "hi") / scale))]
        for j in range(1, f - 1):
            a = inner(c[j - 1], c[j], "lo")
            b = inner(c[j], c[j + 1], "hi")
            mfs.append(MF(f"M{j}", "tri", (a / scale, c[j] / scale, b / scale)))
        mfs.append(MF(f"M{f - 1}", "lt", (inner(c[-2], c[-1], "lo") / scale, c[-1] / scale)))
        return tuple(mfs)

    mfs0, mfs1 = partition(), partition()
    shape = (len(mfs0), len(mfs1))
    if rng.random() < 0.5:
        pairs = rng.uniform(-0.999, 0.999, size=(int(rng.integers(1, 4)), 2))
        pick = rng.integers(0, len(pairs), size=shape)
        a, b = pairs[pick, 0], pairs[pick, 1]
        if rng.random() < 0.5:            # short binary fractions: exact consequents
            # (within (-1, 1): -0.999 would round to -1)
            a, b = (np.clip(np.round(v * 16), -15, 15) / 16 for v in (a, b))
    else:
        a, b = (rng.uniform(-0.999, 0.999, size=shape) for _ in range(2))
    c = rng.uniform(-0.999, 0.999, size=shape)
    return grid_system(n=n, t=t, mfs0=mfs0, mfs1=mfs1, a=a, b=b, c=c, fuzzypi=dict(PAPER_PI))
