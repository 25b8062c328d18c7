"""Any controller into the one system model, and its plans.

:func:`load_controller` reads the paper's controller, a v1 file (:func:`golden.spec.load_spec`)
or a v2 file (:func:`golden.general.spec_toml.load_system`) into its
:class:`~golden.general.system.FuzzySystem`; :func:`controller_plan` and
:func:`controller_system_plan` are the plans of a system, memoised.
"""

from __future__ import annotations

import dataclasses
import functools

from ..spec import V1Controller, load_spec, paper_v1
from .spec_toml import is_v2, load_system
from .system import FuzzySystem

__all__ = ["load_controller", "Loaded", "controller_plan", "controller_system_plan"]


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


@dataclasses.dataclass(frozen=True)
class Loaded:
    """A controller loaded into the one system model: its :class:`FuzzySystem`, the quotient
    its source means by default (``binary32``, the paper's FP2F/FDiv/F2FP, for the paper's
    controller and a v1 file; ``fixed`` for a v2 file or a FuzzySystem) and, for a v1 source,
    its :class:`~golden.spec.V1Controller` (the keys it left out, its canonical text)."""

    system: FuzzySystem
    divider: str
    v1: V1Controller | None = None


def load_controller(spec=None, *, n: int | None = None, t: int | None = None) -> Loaded:
    """Any controller as a :class:`Loaded`: ``spec`` None (the paper's controller), a
    :class:`~golden.spec.V1Controller`, a :class:`FuzzySystem`, or the path of a v1 or v2
    TOML file;
    ``n``/``t`` override its resolution (None: the spec's)."""
    if isinstance(spec, FuzzySystem):
        return Loaded(dataclasses.replace(spec, n=spec.n if n is None else n,
                                          t=spec.t if t is None else t), "fixed")
    if spec is None:
        v1 = paper_v1(**{k: v for k, v in (("n", n), ("t", t)) if v is not None})
    elif isinstance(spec, V1Controller):
        v1 = spec.replace(**{k: v for k, v in (("n", n), ("t", t)) if v is not None})
    else:
        if is_v2(spec):
            return Loaded(load_system(spec, n=n, t=t), "fixed")
        v1 = load_spec(spec, n=n, t=t)
    return Loaded(v1.system, "binary32", v1)
