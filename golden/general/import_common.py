"""What the ``.fis`` and ``.fll`` importers share: the default resolution, the one-line error
with ``file:line``, number parsing and the construction of the :class:`FuzzySystem` (whose own
validation errors get the file's name).

The importers are our own parsers (the package does not import pyfuzzylite).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

from golden.spec import N_RANGE, T_RANGE
from golden.validate import check_int

from .system import FuzzySystem

__all__ = ["DEFAULT_N", "DEFAULT_T", "ImportFailure", "where", "fail", "number",
           "resolution", "read_lines", "make_system", "snap_breakpoints", "port_name",
           "output_range", "ramp"]

#: Resolution of an imported system when none is given (``--n``/``--t``).
DEFAULT_N = 12
DEFAULT_T = 8


class ImportFailure(ValueError):
    """A construct of the file that the hardware cannot do, or a malformed line. The message is
    one line: ``FILE:LINE: what``."""


def where(path, line: int | None) -> str:
    name = Path(path).name if path is not None else "<text>"
    return f"{name}:{line}" if line else name


def fail(path, line, message):
    raise ImportFailure(f"{where(path, line)}: {message}")


def number(text: str, path, line, what: str) -> float:
    """A finite float from ``text`` (else a one-line error naming ``what``)."""
    try:
        v = float(text)
    except ValueError:
        fail(path, line, f"{what}: {text!r} is not a number")
    if not math.isfinite(v):
        fail(path, line, f"{what}: {text!r} is not a finite number")
    return v


def resolution(n, t) -> tuple:
    """``(n, t)`` checked against the project's ranges, the defaults when None."""
    n = DEFAULT_N if n is None else check_int("n", n, *N_RANGE)
    t = DEFAULT_T if t is None else check_int("t", t, *T_RANGE)
    return n, t


def read_lines(path) -> list:
    """The file's lines (a one-line error when it cannot be read)."""
    try:
        text = Path(path).read_text(encoding="utf-8", errors="strict")
    except UnicodeDecodeError:
        try:
            text = Path(path).read_text(encoding="latin-1")
        except OSError as exc:
            raise ImportFailure(f"cannot read {path}: {exc.strerror}") from None
    except OSError as exc:
        raise ImportFailure(f"cannot read {path}: {exc.strerror or exc}") from None
    return text.splitlines()


_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def _column_ok(v: str) -> bool:
    return bool(v) and v == v.strip() and not any(c in v for c in ',"') \
        and not any(ord(c) < 32 for c in v)


def port_name(name: str, path, line, what: str) -> str:
    """A name as the v2 spec takes it (docs/general.md §1): an output's (``what="output"``)
    names a port, so letters, digits and ``_``; an input's (``"input"``) names CSV columns, so
    no commas, quotes, control characters or outer blanks; an MF's (``"MF"``) not empty, not
    ``*``, not starting with ``not ``. Another name is renamed (the offending characters
    become ``_``) with a warning: a name does not change the function."""
    if what == "output":
        ok = bool(_IDENT.match(name))
    elif what == "input":
        ok = _column_ok(name)
    else:
        ok = _column_ok(name) and name != "*" and not name.startswith("not ")
    if ok:
        return name
    if what == "output":
        new = re.sub(r"[^A-Za-z0-9_]", "_", name) or "_"
        if new[0].isdigit():
            new = "_" + new
    else:
        new = re.sub(r'[,"\x00-\x1f]', "_", name.strip()) or "_"
        if new == "*" or new.startswith("not "):
            new = "_" + new.replace(" ", "_")
    import warnings

    from golden.spec import SpecWarning

    rule = ("a name of letters, digits and _: it names a port" if what == "output" else
            "it names CSV columns" if what == "input" else "as a v2 spec takes it")
    warnings.warn(f"{where(path, line)}: {what} {name!r} renamed {new!r} ({rule})", SpecWarning,
                  stacklevel=3)
    return new


def ramp(params) -> tuple:
    """fuzzylite's Ramp (``Ramp start end`` in ``.fll``, ``'rampmf',[start end]`` in the
    ``.fis`` files fuzzylite writes) as ``(kind, params)``: start < end rises from 0 at start
    to 1 at end (``lt`` (start, end)), start > end falls from 1 at end to 0 at start (``rt``
    (end, start)); fuzzylite's degree is (x − s)/(e − s) resp. (s − x)/(s − e) between them,
    exactly the shoulders' (golden.general.smooth). start = end (fuzzylite: nan) is a
    ValueError."""
    start, end = params
    if start == end:
        raise ValueError(f"a ramp needs start != end (fuzzylite's degree is nan), not "
                         f"{start:g}, {end:g}")
    return ("lt", (start, end)) if start < end else ("rt", (end, start))


def output_range(lo: float, hi: float, index: int, line, degenerate: dict) -> tuple:
    """The range an importer declares output ``index`` with: ``(lo, hi)``, or for a degenerate
    declared range (lo = hi, such as MATLAB's ``Range=[0 0]``: a Takagi-Sugeno output's range
    enters neither MATLAB's nor fuzzylite's evaluation) a placeholder, recorded in
    ``degenerate`` (``{index: (point, line)}``) for :func:`make_system` to replace."""
    if lo != hi:
        return lo, hi
    degenerate[index] = (lo, line)
    return lo - 1.0 - abs(lo), hi + 1.0 + abs(hi)


def _point_range(system: FuzzySystem, o: int, point: float) -> tuple:
    """[p - w, p + w] around the declared point p, w the power of two at or above the farthest
    any value of output ``o`` reaches from p over the input box (1 when none does): its middle,
    the value when no rule fires, stays p (MATLAB's rule) and it holds every consequent."""
    from fractions import Fraction

    from .scaling import output_interval

    p = Fraction(point)
    iv = output_interval(system, o)
    reach = max(abs(iv[0] - p), abs(iv[1] - p)) if iv is not None else Fraction(0)
    w = Fraction(1)
    if reach:
        e = reach.numerator.bit_length() - reach.denominator.bit_length()
        while Fraction(2) ** e < reach:
            e += 1
        while Fraction(2) ** (e - 1) >= reach:
            e -= 1
        w = Fraction(2) ** e
    return float(p - w), float(p + w)


def make_system(path, line, *, degenerate: dict | None = None, **kw) -> FuzzySystem:
    """``FuzzySystem(**kw)``; its validation error gets ``FILE:LINE``.

    ``degenerate`` (from :func:`output_range`): the outputs declared with lo = hi get the range
    around that point that holds every consequent over the input box (its middle, the value
    when no rule fires, is the point), with a one-line warning that the declared range was
    ignored. The system then passes :func:`golden.general.checks.check_system` (coverage
    warnings, the outputs' resolution)."""
    import dataclasses
    import warnings

    from golden.spec import SpecWarning

    from .checks import check_system
    from .system import Output

    try:
        system = FuzzySystem(**kw)
    except ValueError as exc:
        fail(path, line, str(exc))
    if degenerate:
        outputs = list(system.outputs)
        for o, (point, at) in sorted(degenerate.items()):
            lo, hi = _point_range(system, o, point)
            outputs[o] = Output(outputs[o].name, lo, hi)
            warnings.warn(f"{where(path, at)}: output {outputs[o].name!r}: the declared range "
                          f"[{point:g}, {point:g}] is empty; ignored (a Takagi-Sugeno output's "
                          f"range does not enter MATLAB's or fuzzylite's evaluation): the "
                          f"range is [{lo:g}, {hi:g}], holding every consequent over the input "
                          f"box, its middle {point:g} the value when no rule fires",
                          SpecWarning, stacklevel=3)
        system = dataclasses.replace(system, outputs=tuple(outputs))
    try:
        return check_system(system, where(path, None), stacklevel=4)
    except ValueError as exc:
        raise ImportFailure(str(exc)) from None


def snap_breakpoints(system: FuzzySystem) -> FuzzySystem:
    """``system`` with every piecewise breakpoint that is off the 2^-T grid after scaling
    rounded (half up) to it, as ``make_general_plan(system, round_breakpoints=True)`` rounds it,
    and a :class:`golden.spec.SpecWarning` stating the largest change in the input's units.

    The result is the system the hardware computes (its plan equals the rounding plan of
    ``system``); a v2 spec written from it loads without the rounding. A rounding that merges
    the two points of a shoulder, or the feet of a triangle or trapezoid, is a ValueError
    asking for a larger T.
    """
    import dataclasses
    import warnings
    from fractions import Fraction

    from golden.spec import SpecWarning

    from ..quantise import rhu_exact
    from .scaling import input_scale
    from .system import MF, Input

    t = system.t
    changes = []
    inputs = []
    for inp in system.inputs:
        scale = input_scale(inp, system.n)
        mfs = []
        for mf in inp.mfs:
            if not mf.piecewise:
                mfs.append(mf)
                continue
            pts = []
            for p in mf.params:
                v = scale.units(p, t)
                if v.denominator != 1:
                    q = rhu_exact(v)
                    exact = Fraction(scale.center) + q * Fraction(scale.scale) / (1 << t)
                    changes.append((abs(exact - Fraction(p)), inp.name, mf.name, p))
                    p = float(exact)
                pts.append(p)
            if pts[0] == pts[-1] or (mf.kind in ("rt", "lt") and pts[0] == pts[1]):
                raise ValueError(f"input {inp.name!r}, MF {mf.name!r}: the points "
                                 f"{list(mf.params)} collapse to {pts} on the 2^-{t} grid after "
                                 f"scaling; give a larger T (--t)")
            mfs.append(MF(mf.name, mf.kind, tuple(pts)))
        inputs.append(dataclasses.replace(inp, mfs=tuple(mfs)) if isinstance(inp, Input)
                      else inp)
    if not changes:
        return system
    big = max(changes, key=lambda c: c[0])
    where_ = f"{system.name}: " if system.name else ""
    warnings.warn(f"{where_}{len(changes)} breakpoint(s) rounded to the 2^-{t} grid after "
                  f"scaling; the largest change is {float(big[0]):.6g} (input {big[1]!r}, MF "
                  f"{big[2]!r}, point {big[3]!r})", SpecWarning, stacklevel=2)
    return dataclasses.replace(system, inputs=tuple(inputs))

