"""The v1 spec file: the paper's two-input Fuzzy-PI controller as TOML, loaded into the one
system model.

A v1 file holds the resolutions N and T, the membership functions of the two inputs, the rule
table (A, B, C per rule), the gains Kp and Ki, the sensor range ymax and the actuator limits
vmin, vmax. :func:`load_spec` reads it (:func:`v1_controller` takes the same values in Python)
into a :class:`V1Controller`: its :class:`~golden.general.system.FuzzySystem` (what every model,
plan and machine reads), the Fuzzy-PI keys the file left out and its canonical text.
:func:`paper_controller` is the controller of the paper (docs/spec.md §3); :func:`as_v1` says a
system as v1 when v1 can. Validation names the field and the allowed range.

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

import collections
import dataclasses
import json
import math
import tomllib
import warnings
from fractions import Fraction
from pathlib import Path

import numpy as np

from .general.system import MF, FuzzySystem, grid_system
from .validate import check_int, check_real, is_number

__all__ = [
    "N_RANGE", "T_RANGE", "F_RANGE", "MF_KINDS", "PI_KEYS", "PAPER_PI", "SpecWarning",
    "one_line_warnings", "V1MF", "V1Controller", "v1_controller", "paper_controller", "paper_v1",
    "load_spec", "read_toml",
    "as_v1", "PAPER_MF_NAMES", "PAPER_CENTRES",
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


# -- one membership function: (name, kind, points) ------------------------------------------

#: One MF of a v1 file as validated: its name, kind (rt, lt, tri) and breakpoints.
V1MF = collections.namedtuple("V1MF", "name kind points")


def _points(kind, points, name) -> tuple:
    """The breakpoints of a v1 MF, validated: its kind's count, finite, strictly increasing."""
    if kind not in MF_KINDS:
        raise ValueError(f"membership function kind must be one of {sorted(MF_KINDS)}, "
                         f"not {kind!r}")
    try:
        points = tuple(points)
    except TypeError:
        raise TypeError(f"membership function {name!r}: points must be a sequence of "
                        f"numbers, not {points!r}") from None
    for p in points:
        if not is_number(p):
            raise TypeError(f"membership function {name!r}: points must be numbers, "
                            f"not {p!r}")
    points = tuple(float(p) for p in points)
    if len(points) != MF_KINDS[kind]:
        raise ValueError(f"membership function {name!r} of kind {kind!r} needs "
                         f"{MF_KINDS[kind]} points, not {len(points)}")
    for p in points:
        if not math.isfinite(p):
            raise ValueError(f"membership function {name!r}: points must be finite, not {p}")
    if any(b <= a for a, b in zip(points, points[1:])):
        raise ValueError(f"membership function {name!r}: points must be strictly "
                         f"increasing (degenerate or unsorted), not {list(points)}")
    return points


def _mf(obj, where) -> tuple:
    """The :data:`V1MF` of one ``[[input<i>]]`` table (or a
    :class:`golden.general.system.MF`, or a V1MF), validated."""
    if isinstance(obj, MF):
        obj = {"name": obj.name, "kind": obj.kind, "points": obj.params}
    elif isinstance(obj, V1MF):
        obj = obj._asdict()
    if not isinstance(obj, dict):
        raise TypeError(f"{where} must be a membership function: a table with kind, points "
                        f"and name ([[{where.split('[')[0]}]]), not {obj!r}")
    unknown = set(obj) - {"kind", "points", "name"}
    if unknown:
        raise ValueError(f"{where}: unknown keys {sorted(unknown)}; allowed: kind, points, "
                         f"name")
    if "kind" not in obj or "points" not in obj:
        raise ValueError(f"{where}: needs 'kind' and 'points'")
    name = str(obj.get("name", ""))
    label = f"{where} ({name})" if name else where
    points = obj["points"]
    if not isinstance(points, (list, tuple)):
        raise ValueError(f"{label}: points must be an array of numbers such as "
                         f"[-0.5, 0.0], not {points!r}")
    bad = [p for p in points if not is_number(p)]
    if bad:
        what = "the string" if isinstance(bad[0], str) else "the value"
        raise ValueError(f"{label}: points must be numbers, not {what} {bad[0]!r}")
    try:
        return V1MF(name, obj["kind"], _points(obj["kind"], points, name))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where}: {exc}") from None


def _support(kind, p) -> tuple:
    """Open interval where the MF is positive (may be infinite)."""
    return {"rt": (-math.inf, p[-1]), "lt": (p[0], math.inf)}.get(kind, (p[0], p[-1]))


def _degree(kind, p, x) -> float:
    """The exact float64 degree of a v1 MF at x."""
    rise = min(max((x - p[0]) / (p[1] - p[0]), 0.0), 1.0)
    fall = min(max((p[-1] - x) / (p[-1] - p[-2]), 0.0), 1.0)
    return {"rt": fall, "lt": rise}.get(kind, rise if x < p[1] else fall)


def _input(idx, mfs, t) -> tuple:
    """The MFs of input ``idx`` as ``(name, kind, points)`` triples, validated: 2..16 of
    them, unique names, breakpoints on [sW.T]."""
    if isinstance(mfs, (str, bytes)) or not hasattr(mfs, "__len__"):
        raise TypeError(f"input{idx} must be a sequence of membership functions "
                        f"([[input{idx}]] tables), not {mfs!r}")
    if not F_RANGE[0] <= len(mfs) <= F_RANGE[1]:
        raise ValueError(f"input{idx} must hold {F_RANGE[0]}..{F_RANGE[1]} membership "
                         f"functions, not {len(mfs)}")
    mfs = tuple(_mf(mf, f"input{idx}[{j}]") for j, mf in enumerate(mfs))
    seen = {}
    for j, (name, _, _) in enumerate(mfs):
        if name and name in seen:
            raise ValueError(f"input{idx}: membership function names must be unique "
                             f"(or empty); {name!r} names input{idx}[{seen[name]}]"
                             f" and input{idx}[{j}]")
        seen.setdefault(name, j)
    scale, limit = 1 << t, 1 << (2 * t)   # [sW.T], W = 2T + 1: integers in [-2^2T, 2^2T - 1]
    for j, (name, kind, points) in enumerate(mfs):
        for p in points:
            k = p * scale
            if k != math.floor(k):
                raise ValueError(f"input{idx}[{j}] ({name or kind}): breakpoint {p} is not a "
                                 f"multiple of 2^-{t} (T = {t}); it is not representable "
                                 f"in [s{2 * t + 1}.{t}]")
            if not -limit <= k <= limit - 1:
                raise ValueError(f"input{idx}[{j}] ({name or kind}): breakpoint {p} is "
                                 f"outside [s{2 * t + 1}.{t}], i.e. "
                                 f"[{-limit / scale}, {(limit - 1) / scale}]")
    return mfs


# -- the rule table -------------------------------------------------------------------------

def _table_entries(key, table, shape) -> None:
    """Name the row or entry of a rule table that is ragged or not a number."""
    if isinstance(table, np.ndarray) or not isinstance(table, (list, tuple)):
        return          # arrays and scalars: the shape check says what is wrong
    if any(not isinstance(r, (list, tuple, np.ndarray)) for r in table):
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


def _table(name, table, shape) -> tuple:
    """Rule table ``rules.<NAME>``, F0 x F1 numbers in (-1, 1), validated."""
    key = f"rules.{name.upper()}"
    _table_entries(key, table, shape)
    try:
        arr = np.asarray(table, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"{key} must be a table of numbers") from None
    if arr.ndim == 2 and any(isinstance(v, (bool, np.bool_)) for row in table for v in row):
        raise TypeError(f"{key} must be a table of numbers, not booleans")
    if arr.shape != shape:
        raise ValueError(f"{key} must be {shape[0]} x {shape[1]} (F0 MFs of x0 by F1 MFs of "
                         f"x1), not {' x '.join(map(str, arr.shape)) or 'a scalar'}")
    bad = ~np.isfinite(arr) | (arr <= -1.0) | (arr >= 1.0)
    if bad.any():
        l, k = map(int, np.argwhere(bad)[0])
        raise ValueError(f"{key}[{l}][{k}] must be in (-1, 1), not {arr[l, k]}")
    return tuple(tuple(float(v) for v in row) for row in arr)


def _pi(kp, ki, ymax, vmin, vmax) -> dict:
    pi = {"kp": check_real("kp", kp, 0.0, 65536.0, hi_open=True),
          "ki": check_real("ki", ki, 0.0, 65536.0, hi_open=True),
          "ymax": check_real("ymax", ymax, 0.0, float(2 ** 20), lo_open=True),
          "vmin": check_real("vmin", vmin, -1024.0, 0.0, lo_open=True),
          "vmax": check_real("vmax", vmax, 0.0, 1024.0, hi_open=True)}
    if not pi["vmin"] < pi["vmax"]:
        raise ValueError(f"vmin must be below vmax, not vmin={pi['vmin']}, vmax={pi['vmax']}")
    return pi


# -- the controller of a v1 file ------------------------------------------------------------

def _mf_names(mfs) -> list:
    """The v1 names where they are usable (non-empty, unique), else MF0, MF1, ..."""
    names = [m[0] for m in mfs]
    ok = all(n and n == n.strip() and n != "*" and not n.startswith("not ") for n in names)
    if ok and len(set(names)) == len(names):
        return names
    return [f"MF{j}" for j in range(len(mfs))]


@dataclasses.dataclass(frozen=True, eq=False)
class V1Controller:
    """A v1 controller loaded into the system model (:func:`v1_controller`,
    :func:`load_spec`).

    ``system`` is the :class:`~golden.general.system.FuzzySystem` every model, plan and
    machine reads (:func:`golden.general.system.grid_system`: inputs ``x0``, ``x1`` on [-1, 1],
    rule l F1 + k, ``min``, ``wtaver``, output ``vd``; its ``fuzzypi`` table None when the file
    left a Fuzzy-PI key out). ``fields`` are the file's values as validated (MFs as ``(name,
    kind, points)``, the Fuzzy-PI keys it left out holding the paper's values), what
    :meth:`replace` and :attr:`text` read; ``missing_pi`` the keys the file left out;
    ``source`` where it was read from (for messages). Two are equal when their fields are.
    """

    system: FuzzySystem
    fields: dict
    missing_pi: tuple = ()
    source: str = ""

    def __eq__(self, other):
        return isinstance(other, V1Controller) and self.text == other.text

    def __getattr__(self, name):
        """The file's fields as attributes: ``n``, ``t``, ``mfs0``, ``mfs1``, ``a``, ``b``,
        ``c``, ``kp`` ... ``vmax``."""
        fields = self.__dict__.get("fields", {})
        if name in fields:
            return fields[name]
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def __hash__(self):
        return hash(self.text)

    @property
    def text(self) -> str:
        """The canonical v1 TOML (what :func:`load_spec` reads back to an equal controller)."""
        f = self.fields
        lines = [f"n = {f['n']}", f"t = {f['t']}"] + \
                [f"{k} = {f[k]!r}" for k in PI_KEYS] + [""]
        for i in (0, 1):
            for name, kind, points in f[f"mfs{i}"]:
                pts = ", ".join(repr(p) for p in points)
                lines += [f"[[input{i}]]", f"name = {json.dumps(name)}", f'kind = "{kind}"',
                          f"points = [{pts}]", ""]
        lines.append("[rules]")
        for key in "abc":
            rows = ",\n    ".join("[" + ", ".join(repr(v) for v in row) + "]"
                                  for row in f[key])
            lines.append(f"{key.upper()} = [\n    {rows},\n]")
        return "\n".join(lines) + "\n"

    def replace(self, **changes) -> "V1Controller":
        """The controller with some fields changed (``n``, ``t``, ``mfs0`` ... ``vmax``),
        validated again."""
        return v1_controller(**(self.fields | changes), missing_pi=self.missing_pi,
                             source=self.source)

    def require_pi(self, design: str = "a Fuzzy-PI design", keys=PI_KEYS) -> None:
        """Raise ValueError when the file left out Fuzzy-PI parameters ``design`` needs."""
        missing = [k for k in keys if k in self.missing_pi]
        if not missing:
            return
        where = f"spec file {self.source!r}: " if self.source else ""
        paper = ", ".join(f"{k} = {PAPER_PI[k]:g}" for k in keys)
        raise ValueError(f"{where}{design} needs {', '.join(keys)}; missing: "
                         f"{', '.join(missing)}. Give them, or add pi_defaults = \"paper\" to "
                         f"take the paper's ({paper})")

    def coverage_gaps(self) -> list:
        """Sub-intervals of [-1, 1) where every MF of some input is 0, as (input, lo, hi)."""
        gaps = []
        for i in (0, 1):
            mfs = self.fields[f"mfs{i}"]
            # [-1, 1) must be inside the union of open supports, except at isolated points
            # where a neighbour reaches 1 (e.g. a triangle's feet meet the next one's centre).
            points = sorted({-1.0, 1.0} | {p for m in mfs for p in m[2] if -1.0 <= p <= 1.0})
            probes = [(lo, hi, (lo + hi) / 2) for lo, hi in zip(points, points[1:])]
            probes += [(p, p, p) for p in points if p < 1.0]
            gaps += [(i, lo, hi) for lo, hi, x in probes
                     if all(_degree(kind, p, x) == 0.0 for _, kind, p in mfs)]
        return gaps

    def quantised_gaps(self, limit: int = 8) -> list:
        """Inputs x = X 2^-N in [-1, 1) where every MF of some input rounds to 0 at N bits.

        A membership degree rounds (half up) to 0 when it is below 2^-(N+1). This can happen
        next to a support's end even when the exact supports leave no gap. Returns up to
        ``limit`` tuples (input, x).
        """
        n = self.fields["n"]
        half, scale = Fraction(1, 1 << (n + 1)), 1 << n
        found = []
        for i in (0, 1):
            covered = []           # integer intervals of X where an MF rounds to >= 1 LSB
            for _, kind, points in self.fields[f"mfs{i}"]:
                p = [Fraction(v) for v in points]
                lo = None if kind == "rt" else p[0] + (p[1] - p[0]) * half
                hi = None if kind == "lt" else p[-1] - (p[-1] - p[-2]) * half
                xlo = -scale if lo is None else max(-scale, math.ceil(lo * scale))
                xhi = scale - 1 if hi is None else min(scale - 1, math.floor(hi * scale))
                if xlo <= xhi:
                    covered.append((xlo, xhi))
            nxt = -scale
            for xlo, xhi in sorted(covered) + [(scale, scale)]:
                if xlo > nxt:
                    found += [(i, x / scale) for x in range(nxt, min(xlo, nxt + limit))]
                nxt = max(nxt, xhi + 1)
                if nxt >= scale:
                    break
        return found[:limit]

    def consequent_excess(self) -> list:
        """Rules whose consequent can leave vd's range [-1, 1 - 2^-N] where the rule is active.

        Interval analysis: over the box where MF l of x0 and MF k of x1 are positive (clipped
        to [-1, 1]), ``A x0 + B x1 + C`` ranges between its values at the box's corners. vd is
        a weighted mean of the consequents, so it can reach its limits (and saturate) only if
        some rule's does. Returns ``[(l, k, lo, hi, (x0 lo, x0 hi), (x1 lo, x1 hi)), ...]``.
        """
        f = self.fields
        top = 1.0 - 2.0 ** -f["n"]
        box = [[(max(_support(kind, p)[0], -1.0), min(_support(kind, p)[1], 1.0))
                for _, kind, p in f[f"mfs{i}"]] for i in (0, 1)]
        found = []
        for l, b0 in enumerate(box[0]):
            for k, b1 in enumerate(box[1]):
                a, b, c = f["a"][l][k], f["b"][l][k], f["c"][l][k]
                values = [a * u + b * v + c for u in b0 for v in b1]
                if min(values) < -1.0 or max(values) > top:
                    found.append((l, k, min(values), max(values), b0, b1))
        return found

    def warn_saturation(self) -> None:
        """Warn (:class:`SpecWarning`, one line) when :meth:`consequent_excess` finds rules."""
        found = self.consequent_excess()
        if not found:
            return
        l, k, lo, hi, b0, b1 = max(found, key=lambda r: max(r[3] - 1.0, -1.0 - r[2]))
        names = [[m[0] or f"MF{j}" for j, m in enumerate(self.fields[f"mfs{i}"])]
                 for i in (0, 1)]
        where = f"{self.source}: " if self.source else ""
        rules = len(names[0]) * len(names[1])
        warnings.warn(f"{where}{len(found)} of {rules} rule consequents can leave vd's range "
                      f"[-1, {1.0 - 2.0 ** -self.fields['n']!r}] (interval analysis), where vd "
                      f"then saturates; e.g. rule [{l}][{k}] ({names[0][l]}, {names[1][k]}) "
                      f"spans [{lo:.4g}, {hi:.4g}] on x0 in [{b0[0]:g}, {b0[1]:g}], x1 in "
                      f"[{b1[0]:g}, {b1[1]:g}]", SpecWarning, stacklevel=2)

    def _warn_gaps(self) -> None:
        where = f"{self.source}: " if self.source else ""
        gaps = self.coverage_gaps()
        if gaps:
            text = "; ".join(f"input{i} on " + (f"x = {lo:g}" if lo == hi else
                                                 f"({lo:g}, {hi:g})") for i, lo, hi in gaps)
            warnings.warn(f"{where}membership functions leave gaps in [-1, 1) ({text}); there "
                          f"the rule strengths sum to 0 and the TS-FIM outputs 0", SpecWarning,
                          stacklevel=4)
        elif qgaps := self.quantised_gaps():
            text = ", ".join(f"input{i} x = {x:g}" for i, x in qgaps)
            warnings.warn(f"{where}at N = {self.fields['n']} every membership degree of an "
                          f"input rounds to 0 at the [sV.N] inputs {text}; there the rule "
                          f"strengths sum to 0 and the TS-FIM outputs 0", SpecWarning,
                          stacklevel=4)


def v1_controller(*, n, t, mfs0, mfs1, a, b, c, kp=2000.0, ki=0.1, ymax=180.0, vmin=-0.2,
                  vmax=0.2, missing_pi=(), source="") -> V1Controller:
    """A v1 controller (docs/spec.md §1-§3), validated as a v1 file is, in the system model.

    Parameters
    ----------
    n, t : int
        Fractional bits N of the signals (4..20) and T of the MF constants (2..12).
    mfs0, mfs1 : sequence
        The MFs of x0 and x1 (2..16 each): ``[[input<i>]]`` tables (``kind`` rt, lt or tri,
        ``points``, ``name``) or :class:`golden.general.system.MF`; breakpoints strictly
        increasing, on the 2^-T grid of [sW.T], W = 2T + 1.
    a, b, c : table
        Rule coefficients, F0 rows by F1 columns, each in (-1, 1): rule l F1 + k pairs MF l
        of x0 with MF k of x1, consequent A x0 + B x1 + C.
    kp, ki, ymax, vmin, vmax : float
        The Fuzzy-PI gains (0 <= K < 65536), sensor range (0 < ymax <= 2^20) and actuator
        limits (vmin <= 0 <= vmax, vmin < vmax, magnitudes below 1024).
    missing_pi : tuple
        The Fuzzy-PI keys the file left out (they hold the paper's values; the system then
        has no ``fuzzypi`` table). ``source``: the file, for messages.
    """
    n, t = check_int("n", n, *N_RANGE), check_int("t", t, *T_RANGE)
    mfs = (_input(0, mfs0, t), _input(1, mfs1, t))
    shape = (len(mfs[0]), len(mfs[1]))
    tables = {k: _table(k, v, shape) for k, v in (("a", a), ("b", b), ("c", c))}
    pi = _pi(kp, ki, ymax, vmin, vmax)
    system = grid_system(
        n=n, t=t, a=tables["a"], b=tables["b"], c=tables["c"],
        fuzzypi=None if missing_pi else dict(pi),
        **{f"mfs{i}": tuple(MF(name=nm, kind=m[1], params=m[2])
                            for nm, m in zip(_mf_names(ms), ms)) for i, ms in enumerate(mfs)})
    v1 = V1Controller(system, dict(n=n, t=t, mfs0=mfs[0], mfs1=mfs[1], **tables, **pi),
                      tuple(missing_pi), source)
    v1._warn_gaps()
    return v1


def paper_controller(*, n: int = 8, t: int = 4, kp: float = 2000.0, ki: float = 0.1,
                     ymax: float = 180.0, vmin: float = -0.2, vmax: float = 0.2) -> FuzzySystem:
    """The controller of the paper (docs/spec.md §3) as a system (:func:`paper_v1` its v1
    form), its ``fuzzypi`` table the given (validated as a v1 file's) or the paper's values.

    Seven MFs per input (LN MN SN ZZ SP MP LP, centres -0.75 .. 0.75 in steps of 0.25); LN is μRT
    (-0.75, -0.5), LP is μLT (0.5, 0.75), the others triangles from the previous centre to the
    next. Rule (l, k): A = B = 1/16, C = (c_l + c_k) / 2.
    """
    return paper_v1(n=n, t=t, kp=kp, ki=ki, ymax=ymax, vmin=vmin, vmax=vmax).system


def paper_v1(*, n: int = 8, t: int = 4, **pi) -> V1Controller:
    """The paper's controller as the :class:`V1Controller` that ``specs/paper.toml`` loads to
    (``pi``: kp, ki, ymax, vmin, vmax)."""
    c = PAPER_CENTRES
    mfs = [{"name": PAPER_MF_NAMES[0], "kind": "rt", "points": (c[0], c[1])}]
    mfs += [{"name": PAPER_MF_NAMES[j], "kind": "tri", "points": (c[j - 1], c[j], c[j + 1])}
            for j in range(1, 6)]
    mfs.append({"name": PAPER_MF_NAMES[6], "kind": "lt", "points": (c[5], c[6])})
    a = tuple(tuple(1 / 16 for _ in c) for _ in c)
    cc = tuple(tuple((cl + ck) / 2 for ck in c) for cl in c)
    return v1_controller(n=n, t=t, mfs0=mfs, mfs1=mfs, a=a, b=a, c=cc, **pi)


def as_v1(system: FuzzySystem) -> V1Controller | None:
    """The v1 controller that ``system`` is, or None when v1 cannot say it exactly.

    Exactly v1: two inputs on [-1, 1] (no centre/scale other than the rule's 0 and 1) with
    2..16 MFs each of kinds rt, lt, tri (strictly increasing points on the 2^-T grid), the full
    grid of rules in row-major order (rule l*F1 + k = MF l of input 0 and k of input 1) with no
    don't-care, negation or OR and weight 1, ``min``, ``wtaver``, one output on [-1, 1] that
    every rule drives with coefficients in (-1, 1), declared on [-1, 1]. The input and output
    names do not matter. ``fuzzypi`` gives kp..vmax (None: the paper's values, marked missing
    as in a v1 file that leaves them out).
    """
    def unit(v):
        return (v.lo, v.hi) == (-1.0, 1.0) and v.center in (None, 0.0) \
            and v.scale in (None, 1.0)

    if system.k != 2 or len(system.outputs) != 1 or system.tnorm != "min" \
            or system.defuzz != "wtaver" or not unit(system.outputs[0]) \
            or not all(map(unit, system.inputs)):
        return None
    f0, f1 = (len(inp.mfs) for inp in system.inputs)
    if len(system.rules) != f0 * f1:
        return None
    table = [[[0.0] * f1 for _ in range(f0)] for _ in range(3)]
    for g, r in enumerate(system.rules):
        l, k = divmod(g, f1)
        if r.antecedents != (l, k) or any(r.negated) or r.connective != "and" \
                or r.weight != 1.0 or r.consequents[0] is None:
            return None
        for j in range(3):
            table[j][l][k] = r.consequents[0][j]
    pi = system.fuzzypi
    try:
        with warnings.catch_warnings():
            # a coverage gap is as valid in v1 as in v2 (and warned about where it is loaded)
            warnings.simplefilter("ignore")
            return v1_controller(
                n=system.n, t=system.t, a=table[0], b=table[1], c=table[2],
                missing_pi=PI_KEYS if pi is None else (),
                **({} if pi is None else {key: pi[key] for key in PI_KEYS}),
                **{f"mfs{i}": inp.mfs for i, inp in enumerate(system.inputs)})
    except (TypeError, ValueError):     # e.g. a kind, breakpoint or coefficient v1 refuses
        return None


# -- the file -------------------------------------------------------------------------------

_TOP_KEYS = {"n", "t", "kp", "ki", "ymax", "vmin", "vmax", "pi_defaults", "input0", "input1",
             "rules"}


def read_toml(path) -> dict:
    """The TOML table of a spec file (v1 or v2); a one-line ValueError naming the file when it
    is missing, unreadable or not TOML."""
    path = Path(path)
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ValueError(f"spec file {str(path)!r} does not exist") from None
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"spec file {str(path)!r} is not valid TOML: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"spec file {str(path)!r} cannot be read: {exc}") from None


def load_spec(path, *, n: int | None = None, t: int | None = None) -> V1Controller:
    """Read a v1 spec file into a :class:`V1Controller`; ``n``/``t`` override the file's
    values."""
    path = Path(path)
    data = read_toml(path)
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
    return v1_controller(n=data["n"] if n is None else n, t=data["t"] if t is None else t,
                         mfs0=tuple(data["input0"]), mfs1=tuple(data["input1"]),
                         a=rules["A"], b=rules["B"], c=rules["C"], missing_pi=missing,
                         source=str(path), **kwargs)
