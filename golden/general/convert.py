"""Between spec v1 (:class:`golden.spec.ControllerSpec`, the paper's machine) and spec v2
(:class:`~golden.general.system.FuzzySystem`).

:func:`from_controller` writes a v1 controller as a general system (inputs ``x0``, ``x1`` on
[-1, 1], the F0 x F1 grid as rules in row-major order, output ``vd`` on [-1, 1], ``min``,
``wtaver``); :func:`to_controller` goes back when the system is exactly a v1 controller (else
None); :func:`load_controller` reads either kind of file into the system model.
"""

from __future__ import annotations

import dataclasses

import functools
import warnings

from ..spec import F_RANGE, PI_KEYS, ControllerSpec, MembershipFunction, load_spec, paper_spec
from .spec_toml import is_v2, load_system
from .system import MF, FuzzySystem, grid_system

__all__ = ["paper_controller", "from_controller", "to_controller", "load_controller", "Loaded",
           "controller_plan", "controller_system_plan"]


def _mf_names(mfs):
    """The v1 names where they are usable (non-empty, unique), else MF0, MF1, ..."""
    names = [m.name for m in mfs]
    ok = all(n and n == n.strip() and n != "*" and not n.startswith("not ") for n in names)
    if ok and len(set(names)) == len(names):
        return names
    return [f"MF{j}" for j in range(len(mfs))]


def from_controller(spec: ControllerSpec) -> FuzzySystem:
    """The v1 controller ``spec`` as a general system that means the same.

    MF names are the v1 names (``MF<j>`` for all of an input when some are empty: v1 refuses
    repeats);
    ``fuzzypi`` holds kp, ki, ymax, vmin, vmax unless the v1 file left some out (then None).

    The output ``vd`` is declared on [-1, 1] with center 0 and scale 1 fixed (values beyond
    saturate, as v1's VD; docs/numerics.md §1), and no-rule-fired gives 0 as in v1, so the general model of every v1
    controller is the v1 machine, bit for bit, with either divider.
    """
    mfs = [tuple(MF(name=nm, kind=m.kind, params=m.points)
                 for nm, m in zip(_mf_names(ms), ms)) for ms in (spec.mfs0, spec.mfs1)]
    fuzzypi = None if spec.missing_pi else {key: getattr(spec, key) for key in PI_KEYS}
    return grid_system(n=spec.n, t=spec.t, mfs0=mfs[0], mfs1=mfs[1], a=spec.a, b=spec.b,
                       c=spec.c, fuzzypi=fuzzypi)


def paper_controller(**kw) -> FuzzySystem:
    """The paper's controller (docs/spec.md §3) as a system, its ``fuzzypi`` table the paper's
    Kp, Ki, ymax, vmin, vmax unless given: keywords ``n``, ``t``, ``kp``, ``ki``, ``ymax``,
    ``vmin``, ``vmax``, validated as a v1 file's (:func:`golden.spec.paper_spec`)."""
    return from_controller(paper_spec(**kw))


def controller_plan(spec, *, coef_guard_bits: int | None = None,
                    mu_guard_bits: int | None = None):
    """The :class:`~golden.general.plan.GeneralPlan` of the system ``spec``, what
    :func:`golden.general.model.evaluate` takes (memoised per system:
    ``controller_plan.cache_clear()`` forgets the plans).

    Parameters
    ----------
    spec : FuzzySystem
        The system (a v1 file's: :func:`load_controller`).
    coef_guard_bits, mu_guard_bits : int, optional
        Bounds of the guard bits (:func:`golden.general.plan.make_general_plan`).
    """
    if not isinstance(spec, FuzzySystem):
        raise TypeError(f"spec must be a FuzzySystem, not {spec!r}")
    return _controller_plan(spec, coef_guard_bits, mu_guard_bits)


@functools.lru_cache(maxsize=256)
def _controller_plan(system, coef_guard_bits, mu_guard_bits):
    from .plan import make_general_plan

    return make_general_plan(system, coef_guard_bits=coef_guard_bits,
                             mu_guard_bits=mu_guard_bits)


controller_plan.cache_clear = _controller_plan.cache_clear


def controller_system_plan(spec):
    """The Fuzzy-PI plan (:class:`golden.plan.GeneralControllerPlan`) of a system with its
    ``fuzzypi`` table: :func:`golden.general.plan.make_system_plan`, memoised per system and
    table.
    """
    if not isinstance(spec, FuzzySystem):
        raise TypeError(f"spec must be a FuzzySystem, not {spec!r}")
    pi = None if spec.fuzzypi is None else tuple(sorted(spec.fuzzypi.items(), key=str))
    return _controller_system_plan(spec, pi)


@functools.lru_cache(maxsize=256)
def _controller_system_plan(system, pi):
    from .plan import make_system_plan

    return make_system_plan(dataclasses.replace(system, fuzzypi=None if pi is None else dict(pi)))


controller_system_plan.cache_clear = _controller_system_plan.cache_clear


def to_controller(system: FuzzySystem) -> ControllerSpec | None:
    """The v1 controller that ``system`` is, or None when v1 cannot say it exactly.

    Exactly v1: two inputs on [-1, 1] (no centre/scale other than the rule's 0 and 1) with
    2..16 MFs each of kinds rt, lt, tri (strictly increasing points on the 2^-T grid), the full
    grid of rules in row-major order (rule l*F1 + k = MF l of input 0 and k of input 1) with no
    don't-care, negation or OR and weight 1, ``min``, ``wtaver``, one output on [-1, 1] that
    every rule drives with coefficients in (-1, 1), declared on [-1, 1]. The input and output names do not matter.
    ``fuzzypi`` gives kp..vmax (None: the paper's values, marked missing as in a v1 file that
    leaves them out).
    """
    if system.k != 2 or len(system.outputs) != 1:
        return None
    if system.tnorm != "min" or system.defuzz != "wtaver":
        return None
    out = system.outputs[0]
    if (out.lo, out.hi) != (-1.0, 1.0) or out.center not in (None, 0.0) \
            or out.scale not in (None, 1.0):
        return None
    for inp in system.inputs:
        if (inp.lo, inp.hi) != (-1.0, 1.0) or inp.center not in (None, 0.0) \
                or inp.scale not in (None, 1.0):
            return None
        if not F_RANGE[0] <= len(inp.mfs) <= F_RANGE[1]:
            return None
        for m in inp.mfs:
            if m.kind not in ("rt", "lt", "tri"):
                return None
            if any(b <= a for a, b in zip(m.params, m.params[1:])):
                return None
    f0, f1 = (len(inp.mfs) for inp in system.inputs)
    if len(system.rules) != f0 * f1:
        return None
    a = [[0.0] * f1 for _ in range(f0)]
    b = [[0.0] * f1 for _ in range(f0)]
    c = [[0.0] * f1 for _ in range(f0)]
    for g, r in enumerate(system.rules):
        l, k = divmod(g, f1)
        if r.antecedents != (l, k) or any(r.negated) or r.connective != "and" \
                or r.weight != 1.0 or r.consequents[0] is None:
            return None
        a[l][k], b[l][k], c[l][k] = r.consequents[0]
    if any(not -1.0 < v < 1.0 for table in (a, b, c) for row in table for v in row):
        return None
    pi = system.fuzzypi
    kwargs = {} if pi is None else {key: pi[key] for key in PI_KEYS}
    mfs = [tuple(MembershipFunction(kind=m.kind, points=m.params, name=m.name)
                 for m in inp.mfs) for inp in system.inputs]
    try:
        with warnings.catch_warnings():
            # a coverage gap is as valid in v1 as in v2 (and warned about where it is loaded)
            warnings.simplefilter("ignore")
            return ControllerSpec(n=system.n, t=system.t, mfs0=mfs[0], mfs1=mfs[1],
                                  a=tuple(map(tuple, a)), b=tuple(map(tuple, b)),
                                  c=tuple(map(tuple, c)),
                                  missing_pi=PI_KEYS if pi is None else (), **kwargs)
    except (TypeError, ValueError):     # e.g. a breakpoint v1's [sW.T] cannot hold
        return None


@dataclasses.dataclass(frozen=True)
class Loaded:
    """A controller loaded into the one system model: its :class:`FuzzySystem`, the quotient
    its source means by default (``binary32``, the paper's FP2F/FDiv/F2FP, for the paper's
    controller and a v1 file; ``fixed`` for a v2 file or a FuzzySystem) and, for a v1 source,
    its :class:`ControllerSpec`."""

    system: FuzzySystem
    divider: str
    v1: ControllerSpec | None = None


def load_controller(spec=None, *, n: int | None = None, t: int | None = None) -> Loaded:
    """Any controller as a :class:`Loaded`: ``spec`` None (the paper's controller), a
    :class:`ControllerSpec`, a :class:`FuzzySystem`, or the path of a v1 or v2 TOML file;
    ``n``/``t`` override its resolution (None: the spec's)."""
    if isinstance(spec, FuzzySystem):
        return Loaded(dataclasses.replace(spec, n=spec.n if n is None else n,
                                          t=spec.t if t is None else t), "fixed")
    if spec is None:
        v1 = paper_spec(**{k: v for k, v in (("n", n), ("t", t)) if v is not None})
    elif isinstance(spec, ControllerSpec):
        v1 = spec.with_resolution(n=n, t=t)
    else:
        if is_v2(spec):
            return Loaded(load_system(spec, n=n, t=t), "fixed")
        v1 = load_spec(spec, n=n, t=t)
    return Loaded(from_controller(v1), "binary32", v1)
