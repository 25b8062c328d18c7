"""Checks of a general system that hold for every way of building it (docs/general.md §1): the
v2 loader (:mod:`golden.general.spec_toml`) and the importers (:mod:`golden.general.fis`,
:mod:`golden.general.fll`) run :func:`check_system` on the system they built.

- **Coverage** (warnings, as v1's ``golden.spec`` warns): an MF that is 0 on the whole
  declared range [lo, hi) of its input (:func:`mfs_outside`), and the parts of an input's
  range where every MF of the input is 0 (:func:`coverage_gaps`): there no rule that needs one
  of its degrees fires.
- **Output resolution** (an error): the scale of every output must resolve its declared
  range (:func:`golden.general.scaling.output_scales`, docs/numerics.md §1).

Coverage is decided on the float64 degrees (:func:`golden.general.smooth.exact_mf`) at every
breakpoint and parameter of the input's MFs that lies in its range, the ends of the range and
the midpoints between neighbours: exact for the piecewise kinds (linear between their points);
for the smooth kinds it sees where their float64 value is 0 at a probe (e.g. a Gaussian far
from its centre) and reports the interval between the neighbouring probes, not the exact
point where the value underflows, nor an isolated zero between two probes.
"""

from __future__ import annotations

import warnings

import numpy as np

from golden.spec import SpecWarning

from .system import FuzzySystem

__all__ = ["coverage_gaps", "mfs_outside", "coverage_warnings", "check_system"]


def _probes(inp):
    """The probe points of an input's range [lo, hi) (increasing) and the kind of each:
    ``("point", x)`` or ``("open", a, b)`` (the open interval between neighbours, probed at its
    midpoint). The top point hi is left out, as v1 checks [-1, 1): an MF whose foot is the
    range's end is not a gap (the hardware feeds hi as one input LSB below it, or rounds to it
    from below)."""
    lo, hi = inp.lo, inp.hi
    pts = sorted({lo, hi} | {float(p) for mf in inp.mfs for p in mf.params if lo <= p <= hi})
    probes = []
    for j, p in enumerate(pts[:-1]):
        probes.append((p, ("point", p)))
        probes.append(((p + pts[j + 1]) / 2, ("open", p, pts[j + 1])))
    return probes


def _degrees(inp, xs):
    from .smooth import exact_mf

    return np.stack([exact_mf(mf, xs) for mf in inp.mfs]) if inp.mfs else np.zeros((0, len(xs)))


def mfs_outside(system: FuzzySystem) -> list:
    """``[(input index, MF index), ...]``: the MFs whose degree is 0 on the whole declared range
    of their input."""
    found = []
    for i, inp in enumerate(system.inputs):
        if not inp.mfs:
            continue
        probes = _probes(inp)
        mu = _degrees(inp, np.array([x for x, _ in probes]))
        found += [(i, j) for j in range(len(inp.mfs)) if not mu[j].any()]
    return found


def coverage_gaps(system: FuzzySystem) -> list:
    """``[(input index, lo, hi, closed_lo, closed_hi), ...]``: the maximal parts of each input's
    declared range where every MF of that input is 0 (``lo == hi``: a single point). Inputs
    without MFs have none."""
    gaps = []
    for i, inp in enumerate(system.inputs):
        if not inp.mfs:
            continue
        probes = _probes(inp)
        zero = ~_degrees(inp, np.array([x for x, _ in probes])).any(axis=0)
        run = None
        for (_, what), z in zip(probes, zero):
            if z:
                if run is None:
                    run = [what, what]
                else:
                    run[1] = what
                continue
            if run is not None:
                gaps.append(_gap(i, run))
                run = None
        if run is not None:
            gaps.append(_gap(i, run))
    return gaps


def _gap(i, run):
    first, last = run
    lo, closed_lo = (first[1], True) if first[0] == "point" else (first[1], False)
    hi, closed_hi = (last[1], True) if last[0] == "point" else (last[2], False)
    return i, lo, hi, closed_lo, closed_hi


def _interval(lo, hi, closed_lo, closed_hi) -> str:
    if lo == hi:
        return f"x = {lo:g}"
    return f"{'[' if closed_lo else '('}{lo:g}, {hi:g}{']' if closed_hi else ')'}"


def coverage_warnings(system: FuzzySystem) -> list:
    """The one-line coverage warnings of ``system`` (without a source prefix): one per MF that
    is 0 on its input's whole range, one per input with gaps."""
    out = []
    for i, j in mfs_outside(system):
        inp = system.inputs[i]
        out.append(f"input {inp.name!r}: MF {inp.mfs[j].name!r} is 0 on the whole range "
                   f"[{inp.lo:g}, {inp.hi:g}) of the input (it lies outside it)")
    by_input = {}
    for i, *gap in coverage_gaps(system):
        by_input.setdefault(i, []).append(_interval(*gap))
    for i, parts in by_input.items():
        inp = system.inputs[i]
        shown = "; ".join(parts[:4]) + (f"; and {len(parts) - 4} more" if len(parts) > 4
                                         else "")
        out.append(f"input {inp.name!r}: its MFs leave gaps in its range [{inp.lo:g}, "
                   f"{inp.hi:g}) (on {shown}); there every degree of the input is 0 and no "
                   f"rule that needs one fires")
    return out


def check_system(system: FuzzySystem, source: str = "", *, stacklevel: int = 2) -> FuzzySystem:
    """Warn (:class:`golden.spec.SpecWarning`, one line each, prefixed ``source: ``) about the
    coverage of ``system`` and refuse (one-line ValueError) an output whose scale cannot resolve
    its declared range (:func:`golden.general.scaling.output_scales`). Returns ``system``.

    Parameters
    ----------
    system : FuzzySystem
        The system as loaded or imported.
    source : str
        The file it came from ("" for none), the prefix of every message.
    stacklevel : int
        Passed to :func:`warnings.warn` (the caller's caller by default).
    """
    from .scaling import output_scales

    where = f"{source}: " if source else ""
    try:
        output_scales(system)
    except ValueError as exc:
        raise ValueError(f"{where}{exc}") from None
    for text in coverage_warnings(system):
        warnings.warn(f"{where}{text}", SpecWarning, stacklevel=stacklevel + 1)
    return system
