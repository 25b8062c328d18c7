"""The declaration of a general Takagi-Sugeno system (spec v2), in physical units.

Everything here is plain data, validated on construction; the TOML loader
(:mod:`golden.general.spec_toml`) and the importers build these objects, the plan, the model,
the reference and the hardware read them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = ["MF", "Input", "Output", "Rule", "FuzzySystem", "MF_POINTS", "PIECEWISE_KINDS",
           "SMOOTH_KINDS", "TNORMS", "DEFUZZ", "CONNECTIVES", "K_RANGE", "grid_system",
           "GRID_INPUTS", "GRID_OUTPUT"]

#: Number of parameters of each MF kind. Piecewise-linear kinds take breakpoints, smooth ones
#: MATLAB's parameter order (gaussmf [sigma, c], gbellmf [a, b, c], sigmf [a, c], ...).
MF_POINTS = {
    "rt": 2, "lt": 2, "tri": 3, "trap": 4,
    "gauss": 2, "gauss2": 4, "gbell": 3, "sig": 2, "dsig": 4, "psig": 4,
    "z": 2, "s": 2, "pi": 4,
}
PIECEWISE_KINDS = ("rt", "lt", "tri", "trap")
SMOOTH_KINDS = ("gauss", "gauss2", "gbell", "sig", "dsig", "psig", "z", "s", "pi")
TNORMS = ("min", "prod")
DEFUZZ = ("wtaver", "wtsum")
CONNECTIVES = ("and", "or")
K_RANGE = (1, 8)


def _finite(v, where):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
        raise ValueError(f"{where} must be a finite number, not {v!r}")
    return float(v)


@dataclass(frozen=True)
class MF:
    """One membership function: ``kind`` (a key of :data:`MF_POINTS`), its parameters in the
    input's physical units, and a name unique within its input.

    Piecewise kinds: ``rt`` (c, d) 1 up to c, falls to 0 at d; ``lt`` (e, f) rises from 0 at e
    to 1 at f; ``tri`` (a, m, b); ``trap`` (a, b, c, d), flat top on [b, c]. Points are
    non-decreasing; equal neighbours make a vertical edge (a step).
    """

    name: str
    kind: str
    params: tuple

    def __post_init__(self):
        if self.kind not in MF_POINTS:
            raise ValueError(f"MF {self.name!r}: kind must be one of {', '.join(MF_POINTS)}, "
                             f"not {self.kind!r}")
        params = tuple(_finite(p, f"MF {self.name!r} parameter") for p in self.params)
        if len(params) != MF_POINTS[self.kind]:
            raise ValueError(f"MF {self.name!r} of kind {self.kind!r} needs "
                             f"{MF_POINTS[self.kind]} parameters, not {len(params)}")
        if self.kind in PIECEWISE_KINDS and any(b < a for a, b in zip(params, params[1:])):
            raise ValueError(f"MF {self.name!r}: points must be non-decreasing, not "
                             f"{list(params)}")
        if self.kind in ("rt", "lt") and params[0] == params[1]:
            raise ValueError(f"MF {self.name!r}: a shoulder needs two different points, not "
                             f"{list(params)}")
        object.__setattr__(self, "params", params)

    @property
    def piecewise(self) -> bool:
        return self.kind in PIECEWISE_KINDS


@dataclass(frozen=True)
class Input:
    """One input: name, physical range [lo, hi] (lo < hi) and its MFs (possibly none: the input
    then appears only in consequents). ``center``/``scale`` override the scaling rule of
    docs/numerics.md (scale a power of two)."""

    name: str
    lo: float
    hi: float
    mfs: tuple = ()
    center: float | None = None
    scale: float | None = None

    def __post_init__(self):
        lo = _finite(self.lo, f"input {self.name!r} range low")
        hi = _finite(self.hi, f"input {self.name!r} range high")
        if not lo < hi:
            raise ValueError(f"input {self.name!r}: range must have lo < hi, not [{lo}, {hi}]")
        object.__setattr__(self, "lo", lo)
        object.__setattr__(self, "hi", hi)
        object.__setattr__(self, "mfs", tuple(self.mfs))
        names = [m.name for m in self.mfs]
        if len(set(names)) != len(names):
            raise ValueError(f"input {self.name!r}: MF names must be unique, not {names}")

    def mf_index(self, name: str) -> int:
        for i, m in enumerate(self.mfs):
            if m.name == name:
                return i
        raise ValueError(f"input {self.name!r} has no MF {name!r}; it has "
                         f"{', '.join(m.name for m in self.mfs) or 'none'}")


@dataclass(frozen=True)
class Output:
    """One output: name and declared physical range [lo, hi] (the no-rule-fired value is its
    middle; the hardware's scale also covers every value the consequents can produce).
    ``scale`` (a power of two) and ``center`` fix the port's scale instead: a value the
    consequents produce beyond it saturates (docs/numerics.md §1), as in a v1 file."""

    name: str
    lo: float
    hi: float
    center: float | None = None
    scale: float | None = None

    def __post_init__(self):
        lo = _finite(self.lo, f"output {self.name!r} range low")
        hi = _finite(self.hi, f"output {self.name!r} range high")
        if not lo < hi:
            raise ValueError(f"output {self.name!r}: range must have lo < hi, not [{lo}, {hi}]")
        object.__setattr__(self, "lo", lo)
        object.__setattr__(self, "hi", hi)


@dataclass(frozen=True)
class Rule:
    """One rule.

    ``antecedents``: one entry per input, the MF index or None (don't care).
    ``negated``: one bool per input (``not`` on that antecedent: 1 − μ).
    ``connective``: ``and`` (the system's t-norm) or ``or`` (max).
    ``weight``: in (0, 1].
    ``consequents``: one entry per output, None (the rule does not drive that output) or the
    tuple ``(a_0, ..., a_{k-1}, c)``: z = c + Σ a_i·x_i in physical units (a constant
    consequent has every a_i = 0).
    """

    antecedents: tuple
    consequents: tuple
    negated: tuple = ()
    connective: str = "and"
    weight: float = 1.0

    def __post_init__(self):
        object.__setattr__(self, "antecedents", tuple(self.antecedents))
        object.__setattr__(self, "consequents", tuple(
            None if c is None else tuple(float(v) for v in c) for c in self.consequents))
        neg = tuple(bool(v) for v in self.negated) or (False,) * len(self.antecedents)
        if len(neg) != len(self.antecedents):
            raise ValueError("rule: negated needs one entry per input")
        object.__setattr__(self, "negated", neg)
        if self.connective not in CONNECTIVES:
            raise ValueError(f"rule connective must be one of {', '.join(CONNECTIVES)}, not "
                             f"{self.connective!r}")
        w = _finite(self.weight, "rule weight")
        if not 0.0 < w <= 1.0:
            raise ValueError(f"rule weight must be in (0, 1], not {w}")
        object.__setattr__(self, "weight", w)


@dataclass(frozen=True)
class FuzzySystem:
    """A general Takagi-Sugeno system: resolution N, T; inputs, outputs, rules; the t-norm of
    ``and`` (``min`` or ``prod``) and the defuzzification (``wtaver`` or ``wtsum``).
    ``fuzzypi`` holds an optional Fuzzy-PI wrapper (kp, ki, ymax, vmin, vmax)."""

    n: int
    t: int
    inputs: tuple
    outputs: tuple
    rules: tuple
    tnorm: str = "min"
    defuzz: str = "wtaver"
    name: str = ""
    fuzzypi: dict | None = field(default=None, compare=False)

    def __post_init__(self):
        object.__setattr__(self, "inputs", tuple(self.inputs))
        object.__setattr__(self, "outputs", tuple(self.outputs))
        object.__setattr__(self, "rules", tuple(self.rules))
        k = len(self.inputs)
        if not K_RANGE[0] <= k <= K_RANGE[1]:
            raise ValueError(f"inputs: a system has {K_RANGE[0]}..{K_RANGE[1]} inputs, not {k}")
        if not self.outputs:
            raise ValueError("outputs: a system needs at least one output")
        if not self.rules:
            raise ValueError("rules: a system needs at least one rule")
        names = [v.name for v in self.inputs + self.outputs]
        if len(set(names)) != len(names):
            raise ValueError(f"inputs and outputs need unique names, not {names}")
        if self.tnorm not in TNORMS:
            raise ValueError(f"tnorm must be one of {', '.join(TNORMS)}, not {self.tnorm!r}")
        if self.defuzz not in DEFUZZ:
            raise ValueError(f"defuzz must be one of {', '.join(DEFUZZ)}, not {self.defuzz!r}")
        for j, r in enumerate(self.rules):
            if len(r.antecedents) != k:
                raise ValueError(f"rule {j + 1}: needs one antecedent per input ({k}), not "
                                 f"{len(r.antecedents)}")
            for i, a in enumerate(r.antecedents):
                if a is not None and not 0 <= a < len(self.inputs[i].mfs):
                    raise ValueError(f"rule {j + 1}: input {self.inputs[i].name!r} has no MF "
                                     f"number {a}")
            if len(r.consequents) != len(self.outputs):
                raise ValueError(f"rule {j + 1}: needs one consequent per output "
                                 f"({len(self.outputs)}), not {len(r.consequents)}")
            for o, c in enumerate(r.consequents):
                if c is not None and len(c) != k + 1:
                    raise ValueError(f"rule {j + 1}, output {self.outputs[o].name!r}: a linear "
                                     f"consequent has k + 1 = {k + 1} numbers "
                                     f"(a_0 .. a_{k - 1}, c), not {len(c)}")

    @property
    def k(self) -> int:
        return len(self.inputs)

    def rules_of(self, o: int) -> tuple:
        """Indices of the rules that drive output ``o``."""
        return tuple(j for j, r in enumerate(self.rules) if r.consequents[o] is not None)


#: Names of the inputs and the output of the paper's machine shape (:func:`grid_system`).
GRID_INPUTS = ("x0", "x1")
GRID_OUTPUT = "vd"


def grid_system(*, n: int, t: int, mfs0, mfs1, a, b, c, fuzzypi: dict | None = None,
                name: str = "") -> FuzzySystem:
    """The paper's machine shape (a v1 controller) as a system: inputs ``x0``, ``x1`` on
    [-1, 1] with the MFs ``mfs0``, ``mfs1`` (:class:`MF`), the F0 x F1 grid of rules in
    row-major order (rule l F1 + k: MF l of x0 and MF k of x1, z = A[l][k] x0 + B[l][k] x1 +
    C[l][k]), ``min``, ``wtaver``, and the output ``vd`` declared on [-1, 1] with centre 0 and
    scale 1 fixed: a value beyond saturates, and no rule fired gives 0 (docs/numerics.md §1)."""
    mfs0, mfs1 = tuple(mfs0), tuple(mfs1)
    inputs = (Input(name=GRID_INPUTS[0], lo=-1.0, hi=1.0, mfs=mfs0),
              Input(name=GRID_INPUTS[1], lo=-1.0, hi=1.0, mfs=mfs1))
    rules = tuple(Rule(antecedents=(l, k),
                       consequents=((float(a[l][k]), float(b[l][k]), float(c[l][k])),))
                  for l in range(len(mfs0)) for k in range(len(mfs1)))
    return FuzzySystem(n=n, t=t, inputs=inputs,
                       outputs=(Output(name=GRID_OUTPUT, lo=-1.0, hi=1.0, center=0.0,
                                       scale=1.0),),
                       rules=rules, tnorm="min", defuzz="wtaver", name=name, fuzzypi=fuzzypi)
