"""Bit-exact model of a general Takagi-Sugeno system, integer numpy, vectorised over samples.

Implements docs/numerics.md §2-§4 on the raw integers of the plan
(:class:`golden.general.plan.GeneralPlan`), stage by stage:

- MFs: each ramp sat(rhu(delta·k, g), 0, 2^M), each vertical edge a step, a triangle or a
  trapezoid the min of its two sides, a smooth MF its table (``golden.general.smooth``);
  a negated antecedent 2^M - mu;
- rule strength, exact: 2^M without antecedents, min / max, or the product t-norm
  s = t_1···t_p; a weight O = (s·W) << shift, every O_r at the plan's So fractional bits;
- per output: Z = rhu(sum_i Aq_i R_i + Cq 2^N, z_shift), NUM = sum O·Z, DEN = sum O (exact),
  then the quotient (wtaver: the fixed divider, or with ``divider="binary32"`` the paper's
  F2FP(fl32(fl32(NUM·2^-(So+zf)) / fl32(DEN·2^-So))) of :mod:`golden.quotient`) or
  rhu(NUM, So + zf - N) - D (wtsum), saturated to [-2^N, 2^N - 1]; DEN = 0 gives the
  output's MID (docs/numerics.md §4).

Every intermediate is int64 where its plan format fits in 63 bits, else exact Python integers
(numpy object arrays), as in :mod:`golden.quotient`.
"""

from __future__ import annotations

import numpy as np

from ..plan import RampPlan
from ..quantise import rhu
from ..quotient import binary32_quotient, check_divider, fixed_quotient, fixed_quotient_int
from .plan import GeneralMFPlan, GeneralPlan, StepPlan

__all__ = ["INT64_BITS", "BINARY32_FRAC_BITS", "evaluate", "evaluate_pair",
           "degree", "divider_violation"]

#: Samples per internal block.
_BLOCK = 1 << 15

#: Widest intermediate (bits, sign included) computed in int64; wider ones use Python ints.
INT64_BITS = 63

#: Most fractional bits of NUM (So + zf) the binary32 conversion takes (golden.float32.fp2f).
BINARY32_FRAC_BITS = 100


def divider_violation(plan: GeneralPlan, divider: str) -> str | None:
    """Why ``divider`` cannot divide the outputs of ``plan`` (one line), or None.

    ``fixed`` always can (a wtsum system has no quotient: it ignores the divider);
    ``binary32`` needs ``wtaver`` and NUM at most :data:`BINARY32_FRAC_BITS` fractional bits.
    """
    check_divider(divider)
    if divider == "fixed":
        return None
    if plan.defuzz != "wtaver":
        return (f"divider {divider} applies to a wtaver system (a weighted average has a "
                f"quotient); this one is {plan.defuzz}, whose outputs are weighted sums")
    for op in plan.outputs:
        if op.rules and op.num.frac_bits > BINARY32_FRAC_BITS:
            return (f"divider {divider}: output {op.name!r} has NUM at {op.num.frac_bits} "
                    f"fractional bits, beyond the {BINARY32_FRAC_BITS} the binary32 "
                    f"conversion takes; use the fixed divider")
    return None


def _side(sp, xf, *, plan: GeneralPlan) -> np.ndarray:
    """One side of a piecewise MF at inputs ``xf`` (already on the 2^-F grid)."""
    n, t, f, one = plan.n, plan.t, plan.f, 1 << plan.m
    if isinstance(sp, StepPlan):
        p = sp.lo << (f - t)
        hit = xf >= p if sp.direction == "rise" else xf <= p
        return np.where(hit, one, 0).astype(np.int64)
    assert isinstance(sp, RampPlan)
    if sp.direction == "fall":
        delta = (sp.hi << (f - t)) - xf
    else:
        delta = xf - (sp.lo << (f - t))
    if sp.product.width > INT64_BITS:
        prod = delta.astype(object) * sp.k
    else:
        prod = delta * sp.k
    return np.clip(rhu(prod, sp.g), 0, one).astype(np.int64)


def degree(mf: GeneralMFPlan, raw, *, plan: GeneralPlan) -> np.ndarray:
    """Membership degree [u(M+1).M] of one MF at raw inputs ``raw`` (int64 array)."""
    raw = np.asarray(raw, dtype=np.int64)
    if mf.table is not None:
        from .smooth import table_degree
        return np.asarray(table_degree(raw, mf.table, n=plan.n), dtype=np.int64)
    xf = raw << (plan.f - plan.n)
    mu = None
    for sp in mf.sides:
        v = _side(sp, xf, plan=plan)
        mu = v if mu is None else np.minimum(mu, v)
    return mu


def _check(plan, raw) -> np.ndarray:
    if not isinstance(plan, GeneralPlan):
        raise TypeError(f"plan must be a GeneralPlan (golden.general.plan.make_general_plan), "
                        f"not {plan!r}")
    arr = np.asarray(raw)
    if arr.dtype.kind not in "iu" and not (arr.dtype == object or arr.size == 0):
        raise TypeError(f"raw must be an integer array of shape (samples, {plan.k}), not an "
                        f"array of {arr.dtype}")
    if arr.ndim == 1 and plan.k == 1:
        arr = arr.reshape(-1, 1)
    if arr.ndim != 2 or arr.shape[1] != plan.k:
        raise ValueError(f"raw must have shape (samples, {plan.k}), not {arr.shape}")
    lo, hi = plan.x.min_int, plan.x.max_int
    if arr.size and (int(arr.min()) < lo or int(arr.max()) > hi):
        raise ValueError(f"raw inputs must be integers in [{lo}, {hi}] (N = {plan.n})")
    return arr.astype(np.int64)


def _block(plan: GeneralPlan, x: np.ndarray, keep: bool, divider: str = "fixed") -> dict:
    n, m = plan.n, plan.m
    one = 1 << m
    s_count = x.shape[0]
    mus = [np.stack([degree(mf, x[:, i], plan=plan) for mf in ip.mfs], axis=1) if ip.mfs
           else np.zeros((s_count, 0), dtype=np.int64) for i, ip in enumerate(plan.inputs)]
    # strengths exact (docs/numerics.md §3): Python integers where So exceeds int64
    wide_o = plan.so + 1 > INT64_BITS
    strengths, weighted = [], []
    for rp in plan.rules:
        terms = []
        for i, j, neg in rp.antecedents:
            d = mus[i][:, j]
            d = one - d if neg else d
            terms.append(d.astype(object) if wide_o else d)
        if not terms:
            s = np.full(s_count, one, dtype=object if wide_o else np.int64)
        elif rp.op == "min":
            s = np.minimum.reduce(terms)
        elif rp.op == "max":
            s = np.maximum.reduce(terms)
        else:
            s = terms[0]
            for tj in terms[1:]:
                s = s * tj                              # exact: no rounding
        strengths.append(s)
        o = s if rp.weight_q is None else s * rp.weight_q
        weighted.append(o << rp.shift if rp.shift else o)
    s_all = np.stack(strengths, axis=1)
    o_all = np.stack(weighted, axis=1)
    vds, nums, dens, zs = [], [], [], []
    for op in plan.outputs:
        if not op.rules:
            num = np.zeros(s_count, dtype=np.int64)
            den = np.zeros(s_count, dtype=np.int64)
            z = np.zeros((s_count, 0), dtype=np.int64)
        else:
            wide = (max(tm.zfull.width for tm in op.terms) > INT64_BITS
                    or op.num.width > INT64_BITS)
            xs = x.astype(object) if wide else x
            cols = []
            for tm in op.terms:
                full = np.full(s_count, tm.cq << n, dtype=object if wide else np.int64)
                for i, a in enumerate(tm.aq):
                    if a:
                        full = full + xs[:, i] * a
                cols.append(rhu(full, op.z_shift))
            z = np.stack(cols, axis=1)
            o = o_all[:, list(op.rules)]
            num = (o.astype(object) if wide and o.dtype != object else o) * z
            num = num.sum(axis=1)
            den = o.sum(axis=1)
            if den.dtype == object and op.den.width <= INT64_BITS:
                den = den.astype(np.int64)
        if op.defuzz == "wtaver" and divider == "binary32":
            # the paper's path on NUM at So + zf and DEN at So fractional bits (0 at DEN = 0)
            vd = binary32_quotient(num, den, n=n, zf=op.zf, vd_q=plan.x,
                                   den_frac=plan.so)["vd"]
        elif op.defuzz == "wtaver":
            if op.rules and op.num.width > INT64_BITS - 1:
                vd = np.array([fixed_quotient_int(int(a), int(b), n=n, zf=op.zf)
                               for a, b in zip(num.tolist(), den.tolist())], dtype=np.int64)
            else:
                vd = fixed_quotient(num.astype(np.int64), den, n=n, zf=op.zf)
        else:
            v = rhu(num, op.wtsum_shift) - op.d
            vd = np.minimum(np.maximum(v, plan.x.min_int), plan.x.max_int).astype(np.int64)
        vd = np.where(den == 0, op.mid, vd).astype(np.int64)
        vds.append(vd)
        if keep:
            nums.append(num)
            dens.append(den)
            zs.append(z)
    out = {"vd": np.stack(vds, axis=1)}
    if keep:
        wide_num = any(np.asarray(a).dtype == object for a in nums)
        out.update(x=x, mu=tuple(mus), s=s_all, o=o_all, z=tuple(zs),
                   num=np.stack(nums, axis=1).astype(object if wide_num else np.int64),
                   den=np.stack(dens, axis=1).astype(
                       object if any(np.asarray(d).dtype == object for d in dens)
                       else np.int64))
    return out


def evaluate(plan: GeneralPlan, raw, *, trace: bool = False, divider: str = "fixed") -> dict:
    """The outputs of a general system for raw inputs (docs/numerics.md §2-§4).

    Parameters
    ----------
    plan : GeneralPlan
        ``golden.general.plan.make_general_plan(system)``.
    raw : array_like of int, shape (samples, k)
        Raw inputs, integers in [-2^N, 2^N - 1], column i = input i (a 1-D array when k = 1).
    trace : bool
        Also return every stage.
    divider : str
        The quotient of the ``wtaver`` outputs: ``"fixed"`` (default) or ``"binary32"`` (the
        paper's FP2F/FDiv/F2FP, :func:`golden.quotient.binary32_quotient`); DEN = 0 gives MID
        with both. ValueError where :func:`divider_violation` names a reason.

    Returns
    -------
    dict
        ``vd``: int64 (samples, outputs), the raw outputs. With ``trace``: ``x`` (samples, k),
        ``mu`` (one (samples, MFs of input i) array per input), ``s`` (samples, rules) the
        strengths before the weight (rule r's in units 2^-``plan.rules[r].s_frac``), ``o``
        (samples, rules) the weighted strengths O_r (units 2^-So; both object arrays where
        So exceeds int64), ``z`` (one (samples, rules of output o)
        array per output, columns in ``plan.outputs[o].rules`` order), ``num`` and ``den``
        (samples, outputs); ``num`` is an object array where it exceeds int64.
    """
    x = _check(plan, raw)
    why = divider_violation(plan, divider)
    if why:
        raise ValueError(why)
    step = max(256, _BLOCK // max(1, len(plan.rules) // 8))
    parts = [_block(plan, x[i:i + step], trace, divider)
             for i in range(0, max(x.shape[0], 1), step)]
    if x.shape[0] == 0:
        parts = [_block(plan, x, trace, divider)]
    out = {}
    for key in parts[0]:
        if isinstance(parts[0][key], tuple):
            out[key] = tuple(np.concatenate([p[key][j] for p in parts])
                             for j in range(len(parts[0][key])))
        else:
            out[key] = np.concatenate([p[key] for p in parts])
    return out


def evaluate_pair(plan: GeneralPlan, x0, x1, *, divider: str = "fixed",
                  output: int = 0) -> np.ndarray:
    """One output of a two-input system for raw inputs given as two arrays: :func:`evaluate`
    on the samples ``(x0, x1)``, returned in the shape of the (broadcast) inputs.

    Parameters
    ----------
    plan : GeneralPlan
        The plan of a system with two inputs (a v1 controller:
        :func:`golden.general.convert.controller_plan`).
    x0, x1 : array_like of int
        Raw inputs 0 and 1, integers in [-2^N, 2^N - 1], the same shape or broadcastable.
    divider : str
        As in :func:`evaluate` (``"binary32"`` is the paper's divider).
    output : int
        Index of the output, 0 <= output < the number of outputs (default 0).

    Returns
    -------
    numpy.ndarray of int64
        The raw output, shape of the inputs.
    """
    if not isinstance(plan, GeneralPlan) or plan.k != 2:
        raise TypeError(f"plan must be the GeneralPlan of a system with two inputs, not "
                        f"{plan!r}")
    if isinstance(output, bool) or not isinstance(output, (int, np.integer)) \
            or not 0 <= output < len(plan.outputs):
        raise ValueError(f"output must be an integer in [0, {len(plan.outputs) - 1}], not "
                         f"{output!r}")
    a, b = np.asarray(x0), np.asarray(x1)
    try:
        a, b = np.broadcast_arrays(a, b)
    except ValueError:
        raise ValueError(f"x0 and x1 must have the same shape, not {a.shape} and "
                         f"{b.shape}") from None
    raw = np.stack([a.reshape(-1), b.reshape(-1)], axis=1)
    return evaluate(plan, raw, divider=divider)["vd"][:, output].reshape(a.shape)
