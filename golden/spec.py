"""The typed description of a Takagi-Sugeno Fuzzy-PI controller.

A :class:`ControllerSpec` holds everything that defines the generated hardware: the resolutions
N and T, the membership functions of the two inputs, the rule table (A, B, C per rule), the gains
Kp and Ki, the sensor range ymax and the actuator limits vmin, vmax. It is loaded from a TOML file
(:func:`load_spec`) or built in Python; :func:`paper_spec` gives the controller of the paper
(docs/spec.md §3). Validation happens at construction and names the field and the allowed range.

TOML layout::

    n = 8                 # fractional bits of the signals (4..20)
    t = 4                 # fractional bits of the MF constants (2..12)
    kp = 2000.0           # kp, ki, ymax, vmin, vmax: the Fuzzy-PI controller's gains, sensor
    ki = 0.1              # range and actuator limits. A TS-FIMM needs none of them; a Fuzzy-PI
    ymax = 180.0          # design needs all five (fuzzypi3: kp, ki, ymax; its limits are the
    vmin = -0.2           # robot scenario's), unless the file says
    vmax = 0.2            #     pi_defaults = "paper"
                          # to take the paper's for those it leaves out (2000, 0.1, 180, ±0.2).

    [[input0]]            # one table per membership function of x0, in order
    name = "LN"
    kind = "rt"           # "rt": 1 below c, falls to 0 at d; points = [c, d]
    points = [-0.75, -0.5]
    [[input0]]
    name = "MN"
    kind = "tri"          # "tri": rises from a to 1 at m, falls to 0 at b; points = [a, m, b]
    points = [-0.75, -0.5, -0.25]
    # ... "lt": 0 below e, rises to 1 at f; points = [e, f]

    [[input1]]
    # ... the same for x1

    [rules]               # F0 rows (MFs of x0) by F1 columns (MFs of x1)
    A = [[0.0625, ...], ...]
    B = [[...], ...]
    C = [[...], ...]
"""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
import warnings
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import numpy as np

from .validate import check_int, check_real

__all__ = [
    "N_RANGE", "T_RANGE", "F_RANGE", "MF_KINDS", "PI_KEYS", "PAPER_PI", "SpecWarning", "one_line_warnings",
    "MembershipFunction", "ControllerSpec",
    "paper_spec", "load_spec", "PAPER_MF_NAMES", "PAPER_CENTRES",
]

#: Supported signal resolutions N (docs/spec.md §1).
N_RANGE = (4, 20)
#: Supported MF-constant resolutions T (docs/spec.md §1).
T_RANGE = (2, 12)
#: Supported number of membership functions per input.
F_RANGE = (2, 16)
#: Membership-function kinds and their number of breakpoints.
MF_KINDS = {"rt": 2, "lt": 2, "tri": 3}

PAPER_MF_NAMES = ("LN", "MN", "SN", "ZZ", "SP", "MP", "LP")
PAPER_CENTRES = (-0.75, -0.5, -0.25, 0.0, 0.25, 0.5, 0.75)


#: The Fuzzy-PI parameters of a spec (docs/spec.md §4): a Fuzzy-PI design needs them given.
PI_KEYS = ("kp", "ki", "ymax", "vmin", "vmax")
#: The paper's values of :data:`PI_KEYS` (``pi_defaults = "paper"``).
PAPER_PI = {"kp": 2000.0, "ki": 0.1, "ymax": 180.0, "vmin": -0.2, "vmax": 0.2}
_PAPER_PI = PAPER_PI


class SpecWarning(UserWarning):
    """A spec that is valid but probably not what was meant (e.g. a gap in MF coverage)."""


def one_line_warnings(prog: str) -> None:
    """Print :class:`SpecWarning` and other ``UserWarning`` as ``prog: warning: message``.

    For command lines: no source line, no file name of the code that warned.
    """
    previous = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, UserWarning):
            import sys

            print(f"{prog}: warning: {message}", file=file or sys.stderr)
        else:
            previous(message, category, filename, lineno, file, line)

    warnings.showwarning = show


def _is_number(v) -> bool:
    return not isinstance(v, (bool, np.bool_)) and isinstance(v, (int, float, np.integer,
                                                                  np.floating))


@dataclass(frozen=True)
class MembershipFunction:
    """One membership function of one input.

    Parameters
    ----------
    kind : str
        ``"rt"`` right trapezoid μRT, points ``(c, d)``: 1 below c, linear to 0 at d;
        ``"lt"`` left trapezoid μLT, points ``(e, f)``: 0 below e, linear to 1 at f;
        ``"tri"`` triangle μT, points ``(a, m, b)``: μLT(a, m) below m, μRT(m, b) from m.
    points : tuple of float
        The breakpoints, strictly increasing.
    name : str
        A linguistic label (informative only).
    """

    kind: str
    points: tuple
    name: str = ""

    def __post_init__(self):
        if self.kind not in MF_KINDS:
            raise ValueError(f"membership function kind must be one of {sorted(MF_KINDS)}, "
                             f"not {self.kind!r}")
        try:
            points = tuple(self.points)
        except TypeError:
            raise TypeError(f"membership function {self.name!r}: points must be a sequence of "
                            f"numbers, not {self.points!r}") from None
        for p in points:
            if isinstance(p, (bool, np.bool_)) or not isinstance(p, (int, float, np.integer,
                                                                     np.floating)):
                raise TypeError(f"membership function {self.name!r}: points must be numbers, "
                                f"not {p!r}")
        object.__setattr__(self, "points", tuple(float(p) for p in points))
        if len(self.points) != MF_KINDS[self.kind]:
            raise ValueError(f"membership function {self.name!r} of kind {self.kind!r} needs "
                             f"{MF_KINDS[self.kind]} points, not {len(self.points)}")
        for p in self.points:
            if not math.isfinite(p):
                raise ValueError(f"membership function {self.name!r}: points must be finite, "
                                 f"not {p}")
        if any(b <= a for a, b in zip(self.points, self.points[1:])):
            raise ValueError(f"membership function {self.name!r}: points must be strictly "
                             f"increasing (degenerate or unsorted), not {list(self.points)}")

    def support(self):
        """Open interval where the function is positive (may be infinite)."""
        if self.kind == "rt":
            return (-math.inf, self.points[1])
        if self.kind == "lt":
            return (self.points[0], math.inf)
        return (self.points[0], self.points[2])

    def evaluate(self, x):
        """The exact membership degree, float64 (no quantisation)."""
        x = np.asarray(x, dtype=np.float64)
        if self.kind == "rt":
            c, d = self.points
            return np.clip((d - x) / (d - c), 0.0, 1.0)
        if self.kind == "lt":
            e, f = self.points
            return np.clip((x - e) / (f - e), 0.0, 1.0)
        a, m, b = self.points
        rise = np.clip((x - a) / (m - a), 0.0, 1.0)
        fall = np.clip((b - x) / (b - m), 0.0, 1.0)
        return np.where(x < m, rise, fall)


def _mf_from_any(obj, where):
    if isinstance(obj, MembershipFunction):
        return obj
    if isinstance(obj, dict):
        unknown = set(obj) - {"kind", "points", "name"}
        if unknown:
            raise ValueError(f"{where}: unknown keys {sorted(unknown)}; allowed: kind, points, "
                             f"name")
        if "kind" not in obj or "points" not in obj:
            raise ValueError(f"{where}: needs 'kind' and 'points'")
        label = f"{where} ({obj['name']})" if obj.get("name") else where
        points = obj["points"]
        if not isinstance(points, (list, tuple)):
            raise ValueError(f"{label}: points must be an array of numbers such as "
                             f"[-0.5, 0.0], not {points!r}")
        bad = [p for p in points if not _is_number(p)]
        if bad:
            what = "the string" if isinstance(bad[0], str) else "the value"
            raise ValueError(f"{label}: points must be numbers, not {what} {bad[0]!r}")
        try:
            return MembershipFunction(kind=obj["kind"], points=tuple(obj["points"]),
                                      name=str(obj.get("name", "")))
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{where}: {exc}") from None
    raise TypeError(f"{where} must be a membership function: a table with kind, points and "
                    f"name ([[{where.split('[')[0]}]]), not {obj!r}")


@dataclass(frozen=True)
class ControllerSpec:
    """A Takagi-Sugeno Fuzzy-PI controller (docs/spec.md §1-§3).

    Parameters
    ----------
    n : int
        Fractional bits N of the signals, 4..20.
    t : int
        Fractional bits T of the MF constants, 2..12; constants are stored in [sW.T], W = 2T + 1.
    mfs0, mfs1 : tuple of MembershipFunction
        Membership functions of x0 and x1 (F0 and F1 of them, 2..16 each).
    a, b, c : tuple of tuple of float
        Rule coefficients, F0 rows by F1 columns, each in (-1, 1). Rule g = l*F1 + k pairs MF l
        of x0 with MF k of x1 and has the consequent A_g*x0 + B_g*x1 + C_g.
    kp, ki : float
        Gains of the input processing module, 0 <= K < 65536; quantised to N fractional bits.
    ymax : float
        Largest magnitude of the sensor value y and set point ysp, 0 < ymax <= 2**20.
    vmin, vmax : float
        Limits of the actuator command r, vmin <= 0 <= vmax, vmin < vmax, magnitudes below 1024.
    """

    n: int
    t: int
    mfs0: tuple
    mfs1: tuple
    a: tuple
    b: tuple
    c: tuple
    kp: float = 2000.0
    ki: float = 0.1
    ymax: float = 180.0
    vmin: float = -0.2
    vmax: float = 0.2
    #: Fuzzy-PI parameters a spec file left out (they then hold the paper's values); not part
    #: of the controller's identity. :meth:`require_pi` refuses them for a Fuzzy-PI design.
    missing_pi: tuple = dataclasses.field(default=(), compare=False, repr=False)
    #: Where the spec was read from ("" when built in Python); for messages only.
    source: str = dataclasses.field(default="", compare=False, repr=False)

    def __post_init__(self):
        set_ = lambda k, v: object.__setattr__(self, k, v)
        set_("n", check_int("n", self.n, *N_RANGE))
        set_("t", check_int("t", self.t, *T_RANGE))
        for idx in (0, 1):
            field = f"mfs{idx}"
            mfs = getattr(self, field)
            if isinstance(mfs, (str, bytes)) or not hasattr(mfs, "__len__"):
                raise TypeError(f"input{idx} must be a sequence of membership functions "
                                f"([[input{idx}]] tables), not {mfs!r}")
            if not F_RANGE[0] <= len(mfs) <= F_RANGE[1]:
                raise ValueError(f"input{idx} must hold {F_RANGE[0]}..{F_RANGE[1]} membership "
                                 f"functions, not {len(mfs)}")
            mfs = tuple(_mf_from_any(mf, f"input{idx}[{j}]") for j, mf in enumerate(mfs))
            seen = {}
            for j, mf in enumerate(mfs):
                if mf.name and mf.name in seen:
                    raise ValueError(f"input{idx}: membership function names must be unique "
                                     f"(or empty); {mf.name!r} names input{idx}[{seen[mf.name]}]"
                                     f" and input{idx}[{j}]")
                seen.setdefault(mf.name, j)
            set_(field, mfs)
            self._check_grid(field, mfs)
        shape = (len(self.mfs0), len(self.mfs1))
        for name in ("a", "b", "c"):
            table = getattr(self, name)
            self._check_table(name, table, shape)
            try:
                arr = np.asarray(table, dtype=np.float64)
            except (TypeError, ValueError):
                raise TypeError(f"rules.{name.upper()} must be a table of numbers") from None
            if arr.ndim == 2 and any(isinstance(v, (bool, np.bool_))
                                     for row in table for v in row):
                raise TypeError(f"rules.{name.upper()} must be a table of numbers, not booleans")
            if arr.shape != shape:
                raise ValueError(f"rules.{name.upper()} must be {shape[0]} x {shape[1]} "
                                 f"(F0 MFs of x0 by F1 MFs of x1), not "
                                 f"{' x '.join(map(str, arr.shape)) or 'a scalar'}")
            bad = ~np.isfinite(arr) | (arr <= -1.0) | (arr >= 1.0)
            if bad.any():
                l, k = map(int, np.argwhere(bad)[0])
                raise ValueError(f"rules.{name.upper()}[{l}][{k}] must be in (-1, 1), "
                                 f"not {arr[l, k]}")
            set_(name, tuple(tuple(float(v) for v in row) for row in arr))
        set_("kp", check_real("kp", self.kp, 0.0, 65536.0, hi_open=True))
        set_("ki", check_real("ki", self.ki, 0.0, 65536.0, hi_open=True))
        set_("ymax", check_real("ymax", self.ymax, 0.0, float(2 ** 20), lo_open=True))
        set_("vmin", check_real("vmin", self.vmin, -1024.0, 0.0, lo_open=True))
        set_("vmax", check_real("vmax", self.vmax, 0.0, 1024.0, hi_open=True))
        if not self.vmin < self.vmax:
            raise ValueError(f"vmin must be below vmax, not vmin={self.vmin}, vmax={self.vmax}")
        where = f"{self.source}: " if self.source else ""
        gaps = self.coverage_gaps()
        if gaps:
            text = "; ".join(f"input{i} on " + (f"x = {lo:g}" if lo == hi else
                                                 f"({lo:g}, {hi:g})") for i, lo, hi in gaps)
            warnings.warn(f"{where}membership functions leave gaps in [-1, 1) ({text}); there "
                          f"the rule strengths sum to 0 and the TS-FIM outputs 0", SpecWarning,
                          stacklevel=3)
        else:
            qgaps = self.quantised_gaps()
            if qgaps:
                text = ", ".join(f"input{i} x = {x:g}" for i, x in qgaps)
                warnings.warn(f"{where}at N = {self.n} every membership degree of an input "
                              f"rounds to 0 at the [sV.N] inputs {text}; there the rule "
                              f"strengths sum to 0 and the TS-FIM outputs 0", SpecWarning,
                              stacklevel=3)

    @staticmethod
    def _check_table(name, table, shape):
        """Name the row or entry of a rule table that is ragged or not a number."""
        key = f"rules.{name.upper()}"
        if isinstance(table, np.ndarray) or not isinstance(table, (list, tuple)):
            return          # arrays and scalars: the shape check below says what is wrong
        rows = [r for r in table if isinstance(r, (list, tuple, np.ndarray))]
        if len(rows) != len(table):
            return
        for l, row in enumerate(table):
            for k, v in enumerate(row):
                if isinstance(v, str):
                    raise TypeError(f"{key}[{l}][{k}] must be a number, not the string {v!r} "
                                    f"(write it without quotes)")
                if isinstance(v, (list, tuple, dict)) or v is None:
                    raise TypeError(f"{key}[{l}][{k}] must be a number, not {v!r}")
        lengths = [len(r) for r in table]
        if len(table) == shape[0] and len(set(lengths)) > 1:
            l = next(j for j, n in enumerate(lengths) if n != shape[1])
            raise ValueError(f"{key} row {l} has {lengths[l]} "
                             f"entr{'y' if lengths[l] == 1 else 'ies'}, not {shape[1]} "
                             f"(one per MF of x1); every row must have {shape[1]}")

    def require_pi(self, design: str = "a Fuzzy-PI design", keys=PI_KEYS) -> None:
        """Raise ValueError when a spec file left out Fuzzy-PI parameters ``design`` needs."""
        missing = [k for k in keys if k in self.missing_pi]
        if not missing:
            return
        where = f"spec file {self.source!r}: " if self.source else ""
        paper = ", ".join(f"{k} = {_PAPER_PI[k]:g}" for k in keys)
        raise ValueError(f"{where}{design} needs {', '.join(keys)}; missing: "
                         f"{', '.join(missing)}. Give them, or add pi_defaults = \"paper\" to "
                         f"take the paper's ({paper})")

    def _check_grid(self, field, mfs):
        scale = 1 << self.t
        limit = 1 << (2 * self.t)   # [sW.T], W = 2T + 1: integers in [-2^2T, 2^2T - 1]
        for j, mf in enumerate(mfs):
            for p in mf.points:
                k = p * scale
                if k != math.floor(k):
                    raise ValueError(f"input{field[-1]}[{j}] ({mf.name or mf.kind}): breakpoint "
                                     f"{p} is not a multiple of 2^-{self.t} (T = {self.t}); "
                                     f"it is not representable in [s{2 * self.t + 1}.{self.t}]")
                if not -limit <= k <= limit - 1:
                    raise ValueError(f"input{field[-1]}[{j}] ({mf.name or mf.kind}): breakpoint "
                                     f"{p} is outside [s{2 * self.t + 1}.{self.t}], i.e. "
                                     f"[{-limit / scale}, {(limit - 1) / scale}]")

    # -- derived --------------------------------------------------------------------------
    @property
    def f0(self) -> int:
        return len(self.mfs0)

    @property
    def f1(self) -> int:
        return len(self.mfs1)

    @property
    def rules(self) -> int:
        return self.f0 * self.f1

    def mfs(self, i):
        """Membership functions of input ``i`` (0 or 1)."""
        return (self.mfs0, self.mfs1)[i]

    def coefficients(self):
        """(A, B, C) as float64 arrays of shape (F0, F1)."""
        return tuple(np.array(getattr(self, k), dtype=np.float64) for k in "abc")

    def coverage_gaps(self):
        """Sub-intervals of [-1, 1) where every MF of some input is 0, as (input, lo, hi)."""
        gaps = []
        for i, mfs in enumerate((self.mfs0, self.mfs1)):
            # [-1, 1) must be inside the union of open supports, except at isolated points
            # where a neighbour reaches 1 (e.g. a triangle's feet meet the next one's centre).
            points = sorted({-1.0, 1.0} | {p for mf in mfs for p in mf.points
                                           if -1.0 <= p <= 1.0})
            probes = []
            for lo, hi in zip(points, points[1:]):
                probes.append(("open", lo, hi, (lo + hi) / 2))
            probes += [("point", p, p, p) for p in points if p < 1.0]
            for what, lo, hi, x in probes:
                if all(float(mf.evaluate(x)) == 0.0 for mf in mfs):
                    gaps.append((i, lo, hi))
        return gaps

    def quantised_gaps(self, limit: int = 8):
        """Inputs x = X 2^-N in [-1, 1) where every MF of some input rounds to 0 at N bits.

        A membership degree rounds (half up) to 0 when it is below 2^-(N+1). This can happen
        next to a support's end even when the exact supports leave no gap. Returns up to
        ``limit`` tuples (input, x).
        """
        half = Fraction(1, 1 << (self.n + 1))
        scale = 1 << self.n
        found = []
        for i, mfs in enumerate((self.mfs0, self.mfs1)):
            # integer intervals of X where each MF rounds to at least one LSB
            covered = []
            for mf in mfs:
                p = [Fraction(v) for v in mf.points]
                if mf.kind == "rt":
                    lo, hi = None, p[1] - (p[1] - p[0]) * half
                elif mf.kind == "lt":
                    lo, hi = p[0] + (p[1] - p[0]) * half, None
                else:
                    lo, hi = p[0] + (p[1] - p[0]) * half, p[2] - (p[2] - p[1]) * half
                xlo = -scale if lo is None else max(-scale, math.ceil(lo * scale))
                xhi = scale - 1 if hi is None else min(scale - 1, math.floor(hi * scale))
                if xlo <= xhi:
                    covered.append((xlo, xhi))
            covered.sort()
            nxt = -scale
            for xlo, xhi in covered + [(scale, scale)]:
                if xlo > nxt:
                    found += [(i, x / scale) for x in range(nxt, min(xlo, nxt + limit))]
                nxt = max(nxt, xhi + 1)
                if nxt >= scale:
                    break
        return found[:limit]

    def consequent_excess(self):
        """Rules whose consequent can leave vd's range [-1, 1 - 2^-N] where the rule is active.

        Interval analysis: over the box where MF l of x0 and MF k of x1 are positive (clipped
        to [-1, 1]), ``A x0 + B x1 + C`` ranges between its values at the box's corners. vd is
        a weighted mean of the consequents, so it can reach its limits (and saturate) only if
        some rule's does. Returns ``[(l, k, lo, hi, (x0 lo, x0 hi), (x1 lo, x1 hi)), ...]``.
        """
        top = 1.0 - 2.0 ** -self.n
        found = []
        for l, mf0 in enumerate(self.mfs0):
            b0 = (max(mf0.support()[0], -1.0), min(mf0.support()[1], 1.0))
            for k, mf1 in enumerate(self.mfs1):
                b1 = (max(mf1.support()[0], -1.0), min(mf1.support()[1], 1.0))
                a, b, c = self.a[l][k], self.b[l][k], self.c[l][k]
                values = [a * u + b * v + c for u in b0 for v in b1]
                lo, hi = min(values), max(values)
                if lo < -1.0 or hi > top:
                    found.append((l, k, lo, hi, b0, b1))
        return found

    def warn_saturation(self) -> None:
        """Warn (:class:`SpecWarning`, one line) when :meth:`consequent_excess` finds rules."""
        found = self.consequent_excess()
        if not found:
            return
        l, k, lo, hi, b0, b1 = max(found, key=lambda r: max(r[3] - 1.0, -1.0 - r[2]))
        names = [mf.name or f"MF{j}" for j, mf in enumerate(self.mfs0)], \
            [mf.name or f"MF{j}" for j, mf in enumerate(self.mfs1)]
        where = f"{self.source}: " if self.source else ""
        warnings.warn(f"{where}{len(found)} of {self.rules} rule consequents can leave vd's "
                      f"range [-1, {1.0 - 2.0 ** -self.n!r}] (interval analysis), where vd then "
                      f"saturates; e.g. rule [{l}][{k}] ({names[0][l]}, {names[1][k]}) spans [{lo:.4g}, {hi:.4g}] on x0 in [{b0[0]:g}, {b0[1]:g}], x1 in "
                      f"[{b1[0]:g}, {b1[1]:g}]", SpecWarning, stacklevel=2)

    def with_resolution(self, *, n=None, t=None) -> "ControllerSpec":
        """The same controller at other resolutions (revalidated)."""
        return dataclasses.replace(self, n=self.n if n is None else n,
                                   t=self.t if t is None else t)

    def replace(self, **changes) -> "ControllerSpec":
        return dataclasses.replace(self, **changes)

    def to_toml(self) -> str:
        """TOML text that :func:`load_spec` reads back to an equal spec."""
        lines = [f"n = {self.n}", f"t = {self.t}", f"kp = {self.kp!r}", f"ki = {self.ki!r}",
                 f"ymax = {self.ymax!r}", f"vmin = {self.vmin!r}", f"vmax = {self.vmax!r}", ""]
        for i, mfs in enumerate((self.mfs0, self.mfs1)):
            for mf in mfs:
                pts = ", ".join(repr(p) for p in mf.points)
                lines += [f"[[input{i}]]", f"name = {json.dumps(mf.name)}",
                          f'kind = "{mf.kind}"', f"points = [{pts}]", ""]
        lines.append("[rules]")
        for key in "abc":
            rows = ",\n    ".join("[" + ", ".join(repr(v) for v in row) + "]"
                                  for row in getattr(self, key))
            lines.append(f"{key.upper()} = [\n    {rows},\n]")
        return "\n".join(lines) + "\n"


def paper_spec(*, n: int = 8, t: int = 4, kp: float = 2000.0, ki: float = 0.1,
               ymax: float = 180.0, vmin: float = -0.2, vmax: float = 0.2) -> ControllerSpec:
    """The controller of the paper as fixed by docs/spec.md §3, in v1 form (what a v1 file of
    it loads to; the system is :func:`golden.general.convert.paper_controller`).

    Seven MFs per input (LN MN SN ZZ SP MP LP, centres -0.75 .. 0.75 in steps of 0.25); LN is μRT
    (-0.75, -0.5), LP is μLT (0.5, 0.75), the others triangles from the previous centre to the
    next. Rule (l, k): A = B = 1/16, C = (c_l + c_k) / 2.
    """
    c = PAPER_CENTRES
    mfs = [MembershipFunction("rt", (c[0], c[1]), PAPER_MF_NAMES[0])]
    mfs += [MembershipFunction("tri", (c[j - 1], c[j], c[j + 1]), PAPER_MF_NAMES[j])
            for j in range(1, 6)]
    mfs.append(MembershipFunction("lt", (c[5], c[6]), PAPER_MF_NAMES[6]))
    a = tuple(tuple(1 / 16 for _ in c) for _ in c)
    cc = tuple(tuple((cl + ck) / 2 for ck in c) for cl in c)
    return ControllerSpec(n=n, t=t, mfs0=tuple(mfs), mfs1=tuple(mfs), a=a, b=a, c=cc,
                          kp=kp, ki=ki, ymax=ymax, vmin=vmin, vmax=vmax)


_TOP_KEYS = {"n", "t", "kp", "ki", "ymax", "vmin", "vmax", "pi_defaults", "input0", "input1",
             "rules"}


def load_spec(path, *, n: int | None = None, t: int | None = None) -> ControllerSpec:
    """Read a spec from a TOML file; ``n``/``t`` override the file's values."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ValueError(f"spec file {str(path)!r} does not exist") from None
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"spec file {str(path)!r} is not valid TOML: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"spec file {str(path)!r} cannot be read: {exc}") from None
    unknown = set(data) - _TOP_KEYS
    if unknown:
        raise ValueError(f"spec file {str(path)!r}: unknown keys {sorted(unknown)}; "
                         f"allowed: {sorted(_TOP_KEYS)}")
    for key in ("input0", "input1", "rules"):
        if key not in data:
            raise ValueError(f"spec file {str(path)!r}: missing [{key}]")
    rules = data["rules"]
    if not isinstance(rules, dict):
        raise ValueError(f"spec file {str(path)!r}: [rules] must hold exactly A, B and C "
                         f"(a table), not {rules!r}")
    if set(rules) != {"A", "B", "C"}:
        extra = sorted(set(rules) - {"A", "B", "C"})
        missing = sorted({"A", "B", "C"} - set(rules))
        parts = []
        if extra:
            hint = [f"{k!r} (keys are upper case: {k.upper()!r})" if k.upper() in "ABC"
                    and len(k) == 1 else repr(k) for k in extra]
            parts.append("unknown " + ", ".join(hint))
        if missing:
            parts.append("missing " + ", ".join(missing))
        raise ValueError(f"spec file {str(path)!r}: [rules] must hold exactly A, B and C; "
                         + "; ".join(parts))
    if n is None and "n" not in data:
        raise ValueError(f"spec file {str(path)!r}: no n given (in the file or as --n)")
    if t is None and "t" not in data:
        raise ValueError(f"spec file {str(path)!r}: no t given (in the file or as --t)")
    for key in ("input0", "input1"):
        if not isinstance(data[key], list):
            raise ValueError(f"spec file {str(path)!r}: {key} must be an array of tables "
                             f"([[{key}]]), not {data[key]!r}")
    defaults = data.get("pi_defaults")
    if defaults not in (None, "paper"):
        raise ValueError(f"spec file {str(path)!r}: pi_defaults must be \"paper\" (take the "
                         f"paper's kp, ki, ymax, vmin, vmax for those not given), not "
                         f"{defaults!r}")
    for key in PI_KEYS:
        if key in data and isinstance(data[key], str):
            raise ValueError(f"spec file {str(path)!r}: {key} must be a number, not the "
                             f"string {data[key]!r} (write it without quotes)")
    for key in ("n", "t"):
        if key in data and isinstance(data[key], str):
            raise ValueError(f"spec file {str(path)!r}: {key} must be an integer, not the "
                             f"string {data[key]!r} (write it without quotes)")
    kwargs = {k: data[k] for k in PI_KEYS if k in data}
    missing = () if defaults == "paper" else tuple(k for k in PI_KEYS if k not in data)
    return ControllerSpec(n=data["n"] if n is None else n, t=data["t"] if t is None else t,
                          mfs0=tuple(data["input0"]), mfs1=tuple(data["input1"]),
                          a=rules["A"], b=rules["B"], c=rules["C"], missing_pi=missing,
                          source=str(path), **kwargs)
