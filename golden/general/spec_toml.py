"""Spec schema v2 (``version = 2``): a general Takagi-Sugeno system in a TOML file.

:func:`load_system` reads a v2 file into a :class:`~golden.general.system.FuzzySystem`,
:func:`to_toml` writes one back (``loads_system(to_toml(s)) == s``; the text is deterministic),
:func:`is_v2` tells a v2 file from a v1 one (``golden.spec``). The schema is documented in
docs/general.md, "The v2 file"; in short::

    version = 2
    name = "tipper"            # optional
    n = 12                     # fractional bits of the ports (4..20)
    t = 6                      # fractional bits of the MF constants (2..12)
    tnorm = "min"              # "min" or "prod" (default "min")
    defuzz = "wtaver"          # "wtaver" or "wtsum" (default "wtaver")

    [[inputs]]
    name = "service"
    range = [0.0, 10.0]        # physical range [lo, hi]
    # center = 5.0, scale = 8.0: override the scaling rule (scale a power of two)
    [[inputs.mfs]]
    name = "poor"
    kind = "trap"              # rt lt tri trap (points) or a smooth kind (params)
    points = [0.0, 0.0, 2.0, 4.0]

    [[outputs]]
    name = "tip"
    range = [0.0, 30.0]

    [[rules]]
    if = ["poor", "*"]         # one entry per input: an MF name, "*" (don't care), "not NAME"
    connective = "and"         # "and" (the t-norm) or "or" (max); default "and"
    weight = 1.0               # in (0, 1]; default 1
    then = { tip = 5.0 }       # per output: a constant or [a_0, ..., a_{k-1}, c]

    [grid]                     # short form, two inputs: the full grid as v1's A/B/C tables
    output = "tip"             # (optional with one output); rule l·F1 + k, before [[rules]]
    A = [[...], ...]           # F0 rows by F1 columns: z = A·x_0 + B·x_1 + C

    [fuzzypi]                  # optional: the Fuzzy-PI wrapper (all five keys, or
    kp = 2000.0                #   pi_defaults = "paper": the paper's for those left out)
    ki = 0.1
    ymax = 180.0
    vmin = -0.2
    vmax = 0.2
    [[fuzzypi.channels]]       # optional, --channels C: one entry per channel, each
    vmax = 0.35                #   overriding some of kp, ki, ymax, vmin, vmax (docs/fuzzypi.md)

Every error is a :class:`ValueError` with a one-line message that starts with the file and
names the field (indices count from 0), e.g.
``spec.toml: rules[3].if[1]: input 'service' has no MF 'great'; it has poor, good, excellent``.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from fractions import Fraction

from ..spec import N_RANGE, PAPER_PI, PI_KEYS, T_RANGE, read_toml
from ..validate import is_number
from .checks import check_system
from .scaling import input_scale, scale_rule
from .system import (CONNECTIVES, DEFUZZ, K_RANGE, MF, MF_POINTS, PIECEWISE_KINDS, TNORMS,
                     FuzzySystem, Input, Output, Rule)

__all__ = ["VERSION", "SMOOTH_PARAMS", "MAX_PI_CHANNELS", "is_v2", "load_system",
           "loads_system", "to_toml", "rule_scale", "pi_channels"]

#: The schema version of this module's files.
VERSION = 2

#: Parameter names of the smooth kinds, in MATLAB's order (for messages and the docs).
SMOOTH_PARAMS = {
    "gauss": "sigma, c", "gauss2": "sigma1, c1, sigma2, c2", "gbell": "a, b, c", "sig": "a, c",
    "dsig": "a1, c1, a2, c2", "psig": "a1, c1, a2, c2", "z": "a, b", "s": "a, b",
    "pi": "a, b, c, d",
}
_POINT_NAMES = {"rt": "c, d", "lt": "e, f", "tri": "a, m, b", "trap": "a, b, c, d"}

_TOP_KEYS = ("version", "name", "n", "t", "tnorm", "defuzz", "inputs", "outputs", "grid",
             "rules", "fuzzypi")
_GRID_KEYS = ("output", "A", "B", "C")
_INPUT_KEYS = ("name", "range", "center", "scale", "mfs")
_MF_KEYS = ("name", "kind", "points", "params")
_OUTPUT_KEYS = ("name", "range", "center", "scale")
_RULE_KEYS = ("if", "connective", "weight", "then")

#: Input and output names: they become CSV columns and Verilog port suffixes.
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
#: Most ``[[fuzzypi.channels]]`` entries (the largest ``--channels``).
MAX_PI_CHANNELS = 4096
_PI_LIMITS = {"kp": (0.0, 65536.0, False, True), "ki": (0.0, 65536.0, False, True),
              "ymax": (0.0, float(2 ** 20), True, False), "vmin": (-1024.0, 0.0, True, False),
              "vmax": (0.0, 1024.0, False, True)}


class _Err:
    """Builds the one-line messages: ``<file>: <field>: <text>``."""

    def __init__(self, source):
        self.source = source

    def __call__(self, field, text):
        where = f"{self.source}: " if self.source else ""
        return ValueError(f"{where}{field}: {text}" if field else f"{where}{text}")


def _what(v) -> str:
    if isinstance(v, str):
        return f"the string {v!r}"
    if isinstance(v, dict):
        return "a table"
    if isinstance(v, list):
        return f"the array {v!r}"
    return repr(v)


def _number(err, field, v, *, finite=True):
    if not is_number(v):
        hint = " (write it without quotes)" if isinstance(v, str) else ""
        raise err(field, f"must be a number, not {_what(v)}{hint}")
    if finite and not math.isfinite(float(v)):
        raise err(field, f"must be a finite number, not {v}")
    return float(v)


def _name(err, field, v, *, ident):
    """``ident="port"``: letters, digits, _ (an output: it names a port and CSV columns);
    ``"column"``: any text a CSV header can hold (an input: it names CSV columns); ``False``:
    an MF name (not '*', not starting with 'not ')."""
    if not isinstance(v, str):
        raise err(field, f"must be a string, not {_what(v)}")
    if ident == "port" and not _IDENT.match(v):
        raise err(field, f"must be a name of letters, digits and _ (not starting with a digit; "
                         f"it names the port vd_<name> and CSV columns), not {v!r}")
    if ident == "column" and (not v or v != v.strip() or any(c in v for c in ',"')
                              or any(ord(c) < 32 for c in v)):
        raise err(field, f"must be a non-empty name without leading or trailing blanks, "
                         f"commas, quotes or control characters (it names CSV columns), not "
                         f"{v!r}")
    if not ident:
        if not v or v != v.strip() or v == "*" or v.startswith("not ") \
                or any(ord(c) < 32 for c in v):
            raise err(field, f"must be a non-empty name without leading or trailing blanks, "
                             f"not '*' and not starting with 'not ', not {v!r}")
    return v


def _unknown(err, field, table, allowed):
    extra = [k for k in table if k not in allowed]
    if extra:
        raise err(field, f"unknown key{'s' if len(extra) > 1 else ''} "
                         f"{', '.join(map(repr, extra))}; allowed: {', '.join(allowed)}")


def _table_array(err, field, v, *, header):
    if not isinstance(v, list) or not all(isinstance(x, dict) for x in v):
        raise err(field, f"must be an array of tables ([[{header}]]), not {_what(v)}")
    return v


def _range(err, field, v):
    if not isinstance(v, list) or len(v) != 2:
        raise err(field, f"must be [lo, hi] (two numbers), not {_what(v)}")
    lo = _number(err, f"{field}[0]", v[0])
    hi = _number(err, f"{field}[1]", v[1])
    if not lo < hi:
        raise err(field, f"must have lo < hi, not [{v[0]!r}, {v[1]!r}]")
    return lo, hi


def rule_scale(lo: float, hi: float) -> tuple[Fraction, Fraction]:
    """(c, s) of the scaling rule of docs/numerics.md §1 for the range [lo, hi], as exact
    fractions (:func:`golden.general.scaling.scale_rule`)."""
    sc = scale_rule(lo, hi)
    return Fraction(sc.center), Fraction(sc.scale)


def _is_pow2(v: float) -> bool:
    m, _ = math.frexp(v)
    return v > 0 and m == 0.5


def _check_points(err, field, mf: MF, c: Fraction, s: Fraction, t: int):
    """Piecewise breakpoints must land on the 2^-T grid after scaling, inside [sW.T]."""
    limit = 1 << (2 * t)
    for q, p in enumerate(mf.params):
        raw = (Fraction(p) - c) / s * (1 << t)
        if raw.denominator != 1:
            need = max(0, t + (raw.denominator.bit_length() - 1))
            bits = raw.denominator.bit_length() - 1
            extra = (f"it needs T = {need}" if raw.denominator == 1 << bits
                     else "no T represents it")
            raise err(f"{field}.points[{q}]", f"breakpoint {p!r} is (p - center)/scale = "
                      f"{float((Fraction(p) - c) / s)!r} after scaling (center {float(c)!r}, "
                      f"scale {float(s)!r}), not a multiple of 2^-{t} (T = {t}); {extra}")
        if not -limit < raw < limit:
            raise err(f"{field}.points[{q}]", f"breakpoint {p!r} is outside the MF constants' "
                      f"range |(p - center)/scale| < 2^{t} (format [s{2 * t + 1}.{t}]) "
                      f"after scaling (center {float(c)!r}, scale {float(s)!r})")


def _load_mf(err, field, tab, t):
    _unknown(err, field, tab, _MF_KEYS)
    if "name" not in tab:
        raise err(field, "needs a name")
    name = _name(err, f"{field}.name", tab["name"], ident=False)
    if "kind" not in tab:
        raise err(field, f"needs a kind: one of {', '.join(MF_POINTS)}")
    kind = tab["kind"]
    if kind not in MF_POINTS:
        raise err(f"{field}.kind", f"must be one of {', '.join(MF_POINTS)}, not {_what(kind)}")
    key = "points" if kind in PIECEWISE_KINDS else "params"
    other = "params" if key == "points" else "points"
    names = _POINT_NAMES.get(kind) or SMOOTH_PARAMS[kind]
    if other in tab:
        raise err(f"{field}.{other}", f"kind {kind!r} takes {key} = [{names}], not {other}")
    if key not in tab:
        raise err(field, f"kind {kind!r} needs {key} = [{names}]")
    vals = tab[key]
    if not isinstance(vals, list):
        raise err(f"{field}.{key}", f"must be an array [{names}], not {_what(vals)}")
    vals = [_number(err, f"{field}.{key}[{q}]", v) for q, v in enumerate(vals)]
    if len(vals) != MF_POINTS[kind]:
        raise err(f"{field}.{key}", f"kind {kind!r} takes {MF_POINTS[kind]} numbers "
                                    f"[{names}], not {len(vals)}")
    if kind in PIECEWISE_KINDS:
        for q in range(1, len(vals)):
            if vals[q] < vals[q - 1]:
                raise err(f"{field}.points", f"must be non-decreasing (equal neighbours make a "
                                             f"vertical edge), not {vals}")
        if kind in ("rt", "lt") and vals[0] == vals[1]:
            raise err(f"{field}.points", f"a shoulder ({kind}) needs two different points, not "
                                         f"{vals}")
        if kind in ("tri", "trap") and vals[0] == vals[-1]:
            raise err(f"{field}.points", f"the feet of a {kind} must differ, not {vals}")
    try:
        return MF(name=name, kind=kind, params=tuple(vals))
    except ValueError as exc:
        raise err(field, str(exc)) from None


def _load_input(err, field, tab, t):
    _unknown(err, field, tab, _INPUT_KEYS)
    if "name" not in tab:
        raise err(field, "needs a name")
    name = _name(err, f"{field}.name", tab["name"], ident="column")
    if "range" not in tab:
        raise err(field, f"input {name!r} needs range = [lo, hi] (physical units)")
    lo, hi = _range(err, f"{field}.range", tab["range"])
    center, scale = _center_scale(err, field, tab)
    if scale is not None:
        c, s = rule_scale(lo, hi)
        c = Fraction(center) if center is not None else c
        s = Fraction(scale)
        if not (c - s <= Fraction(lo) and Fraction(hi) <= c + s):
            raise err(field, f"center {float(c)!r} and scale {float(s)!r} cover "
                             f"[{float(c - s)!r}, {float(c + s)!r}], which must contain the "
                             f"range [{lo!r}, {hi!r}]")
    mfs = []
    if "mfs" in tab:
        for j, mt in enumerate(_table_array(err, f"{field}.mfs", tab["mfs"],
                                            header="inputs.mfs")):
            mfs.append(_load_mf(err, f"{field}.mfs[{j}]", mt, t))
        seen = {}
        for j, m in enumerate(mfs):
            if m.name in seen:
                raise err(f"{field}.mfs[{j}].name", f"input {name!r} already has an MF "
                                                    f"{m.name!r} (mfs[{seen[m.name]}])")
            seen[m.name] = j
    inp = Input(name=name, lo=lo, hi=hi, mfs=tuple(mfs), center=center, scale=scale)
    try:
        sc = input_scale(inp, N_RANGE[0])
    except ValueError as exc:
        raise err(field, str(exc)) from None
    c, s = Fraction(sc.center), Fraction(sc.scale)
    for j, m in enumerate(mfs):
        if m.piecewise:
            _check_points(err, f"{field}.mfs[{j}]", m, c, s, t)
    return inp


def _center_scale(err, field, tab) -> tuple:
    """``(center, scale)`` of an input or output table (None where not given; scale a power of
    two)."""
    center = scale = None
    if "center" in tab:
        center = _number(err, f"{field}.center", tab["center"])
    if "scale" in tab:
        scale = _number(err, f"{field}.scale", tab["scale"])
        if not _is_pow2(scale):
            raise err(f"{field}.scale", f"must be a positive power of two (1, 2, 0.5, ...), "
                                        f"not {tab['scale']!r}")
    return center, scale


def _load_output(err, field, tab):
    _unknown(err, field, tab, _OUTPUT_KEYS)
    if "name" not in tab:
        raise err(field, "needs a name")
    name = _name(err, f"{field}.name", tab["name"], ident="port")
    if "range" not in tab:
        raise err(field, f"output {name!r} needs range = [lo, hi] (physical units)")
    lo, hi = _range(err, f"{field}.range", tab["range"])
    center, scale = _center_scale(err, field, tab)
    if center is not None and scale is None:
        raise err(f"{field}.center", "an output's center needs its scale too")
    return Output(name=name, lo=lo, hi=hi, center=center, scale=scale)


def _load_rule(err, field, tab, inputs, outputs):
    _unknown(err, field, tab, _RULE_KEYS)
    k = len(inputs)
    if "if" not in tab:
        raise err(field, f"needs if = [...] with one entry per input ({k}: "
                         f"{', '.join(i.name for i in inputs)}): an MF name, '*' or 'not NAME'")
    ante = tab["if"]
    if not isinstance(ante, list):
        raise err(f"{field}.if", f"must be an array with one entry per input, not {_what(ante)}")
    if len(ante) != k:
        raise err(f"{field}.if", f"needs one entry per input ({k}: "
                                 f"{', '.join(i.name for i in inputs)}), not {len(ante)}")
    idx, neg = [], []
    for i, (entry, inp) in enumerate(zip(ante, inputs)):
        f = f"{field}.if[{i}]"
        if not isinstance(entry, str):
            raise err(f, f"must be a string (an MF name of input {inp.name!r}, '*' or "
                         f"'not NAME'), not {_what(entry)}")
        if entry.strip() == "*":
            idx.append(None)
            neg.append(False)
            continue
        mf_name, negated = entry, False
        if entry.startswith("not ") or entry.startswith("not\t"):
            mf_name, negated = entry[4:].strip(), True
        names = [m.name for m in inp.mfs]
        if mf_name not in names:
            has = ", ".join(names) if names else "none (only '*' is allowed)"
            raise err(f, f"input {inp.name!r} has no MF {mf_name!r}; it has {has}")
        idx.append(names.index(mf_name))
        neg.append(negated)
    conn = tab.get("connective", "and")
    if conn not in CONNECTIVES:
        raise err(f"{field}.connective", f"must be one of {', '.join(CONNECTIVES)}, not "
                                         f"{_what(conn)}")
    weight = 1.0
    if "weight" in tab:
        weight = _number(err, f"{field}.weight", tab["weight"])
        if not 0.0 < weight <= 1.0:
            raise err(f"{field}.weight", f"must be in (0, 1], not {tab['weight']!r}")
    if "then" not in tab:
        raise err(field, f"needs then = {{ <output> = <number> or [a_0, ..., a_{k - 1}, c] }} "
                         f"(outputs: {', '.join(o.name for o in outputs)})")
    then = tab["then"]
    if not isinstance(then, dict):
        raise err(f"{field}.then", f"must be a table {{ <output> = ... }}, not {_what(then)}")
    if not then:
        raise err(f"{field}.then", f"must drive at least one output (outputs: "
                                   f"{', '.join(o.name for o in outputs)})")
    out_names = [o.name for o in outputs]
    for key in then:
        if key not in out_names:
            raise err(f"{field}.then.{key}", f"there is no output {key!r}; the outputs are "
                                             f"{', '.join(out_names)}")
    cons = []
    for o in outputs:
        if o.name not in then:
            cons.append(None)
            continue
        v = then[o.name]
        f = f"{field}.then.{o.name}"
        if is_number(v):
            cons.append((0.0,) * k + (_number(err, f, v),))
        elif isinstance(v, list):
            if len(v) != k + 1:
                raise err(f, f"a linear consequent has k + 1 = {k + 1} numbers "
                             f"[a_0, ..., a_{k - 1}, c] (z = c + sum a_i x_i), not {len(v)}")
            cons.append(tuple(_number(err, f"{f}[{q}]", x) for q, x in enumerate(v)))
        else:
            raise err(f, f"must be a number (a constant) or an array [a_0, ..., a_{k - 1}, c], "
                         f"not {_what(v)}")
    return Rule(antecedents=tuple(idx), consequents=tuple(cons), negated=tuple(neg),
                connective=conn, weight=weight)


def _load_grid(err, tab, inputs, outputs):
    """The short form of a full grid of a two-input system: rule l·F1 + k (MF l of input 0, MF
    k of input 1) has z = A[l][k]·x_0 + B[l][k]·x_1 + C[l][k], as the [rules] of v1."""
    if not isinstance(tab, dict):
        raise err("grid", f"must be a table [grid] with A, B, C, not {_what(tab)}")
    _unknown(err, "grid", tab, _GRID_KEYS)
    if len(inputs) != 2 or not all(i.mfs for i in inputs):
        raise err("grid", f"the A/B/C grid is for two inputs that both have MFs, not "
                          f"{len(inputs)} input{'s' if len(inputs) != 1 else ''}"
                          + ("" if len(inputs) != 2 else " (one without MFs)")
                          + "; write [[rules]]")
    names = [o.name for o in outputs]
    if "output" in tab:
        out = tab["output"]
        if out not in names:
            shown = repr(out) if isinstance(out, str) else _what(out)
            raise err("grid.output", f"there is no output {shown}; the outputs are "
                                     f"{', '.join(names)}")
    elif len(outputs) == 1:
        out = names[0]
    else:
        raise err("grid", f"needs output = <name> (the outputs are {', '.join(names)})")
    missing = [key for key in "ABC" if key not in tab]
    if missing:
        raise err("grid", f"needs A, B and C; missing {', '.join(missing)}")
    f0, f1 = len(inputs[0].mfs), len(inputs[1].mfs)
    tables = {}
    for key in "ABC":
        t = tab[key]
        if not isinstance(t, list) or len(t) != f0:
            raise err(f"grid.{key}", f"must be {f0} rows (one per MF of {inputs[0].name!r}) of "
                                     f"{f1} numbers (one per MF of {inputs[1].name!r}), not "
                                     f"{_what(t) if not isinstance(t, list) else len(t)}"
                                     + (" rows" if isinstance(t, list) else ""))
        for l, row in enumerate(t):
            if not isinstance(row, list) or len(row) != f1:
                raise err(f"grid.{key}[{l}]", f"must be {f1} numbers (one per MF of "
                                              f"{inputs[1].name!r}), not "
                                              f"{len(row) if isinstance(row, list) else _what(row)}")
        tables[key] = [[_number(err, f"grid.{key}[{l}][{k}]", v) for k, v in enumerate(row)]
                       for l, row in enumerate(t)]
    o = names.index(out)
    rules = []
    for l in range(f0):
        for k in range(f1):
            cons = [None] * len(outputs)
            cons[o] = (tables["A"][l][k], tables["B"][l][k], tables["C"][l][k])
            rules.append(Rule(antecedents=(l, k), consequents=tuple(cons)))
    return rules


def _load_fuzzypi(err, tab):
    if not isinstance(tab, dict):
        raise err("fuzzypi", f"must be a table [fuzzypi] with {', '.join(PI_KEYS)}, not "
                             f"{_what(tab)}")
    _unknown(err, "fuzzypi", tab, PI_KEYS + ("pi_defaults", "channels"))
    defaults = tab.get("pi_defaults")
    if defaults not in (None, "paper"):
        raise err("fuzzypi.pi_defaults", f"must be \"paper\" (the paper's kp, ki, ymax, vmin, "
                                         f"vmax for those not given), not {_what(defaults)}")
    missing = [k for k in PI_KEYS if k not in tab]
    if missing and defaults is None:
        raise err("fuzzypi", f"needs all of {', '.join(PI_KEYS)}; missing {', '.join(missing)} "
                             f"(or add pi_defaults = \"paper\" to take the paper's)")
    out = {}
    for key in PI_KEYS:
        if key not in tab:
            out[key] = PAPER_PI[key]
            continue
        v = _number(err, f"fuzzypi.{key}", tab[key])
        lo, hi, lo_open, hi_open = _PI_LIMITS[key]
        if (v <= lo if lo_open else v < lo) or (v >= hi if hi_open else v > hi):
            raise err(f"fuzzypi.{key}", f"must be in {'(' if lo_open else '['}{lo:g}, {hi:g}"
                                        f"{')' if hi_open else ']'}, not {tab[key]!r}")
        out[key] = v
    if not out["vmin"] < out["vmax"]:
        raise err("fuzzypi", f"vmin must be below vmax, not vmin = {out['vmin']!r}, vmax = "
                             f"{out['vmax']!r}")
    if "channels" in tab:
        out["channels"] = _load_pi_channels(err, tab["channels"], out)
    return out


def _load_pi_channels(err, entries, base):
    """``[[fuzzypi.channels]]``: per channel the keys it overrides (a tuple of dicts, in
    :data:`PI_KEYS` order), each checked as in ``[fuzzypi]`` and with vmin below vmax once
    merged with ``base``."""
    entries = _table_array(err, "fuzzypi.channels", entries, header="fuzzypi.channels")
    if not 1 <= len(entries) <= MAX_PI_CHANNELS:
        raise err("fuzzypi.channels", f"must hold 1..{MAX_PI_CHANNELS} entries (one per "
                                      f"channel), not {len(entries)}")
    out = []
    for c, tab in enumerate(entries):
        where = f"fuzzypi.channels[{c}]"
        _unknown(err, where, tab, PI_KEYS)
        own = {}
        for key in PI_KEYS:
            if key not in tab:
                continue
            v = _number(err, f"{where}.{key}", tab[key])
            lo, hi, lo_open, hi_open = _PI_LIMITS[key]
            if (v <= lo if lo_open else v < lo) or (v >= hi if hi_open else v > hi):
                raise err(f"{where}.{key}", f"must be in {'(' if lo_open else '['}{lo:g}, "
                                            f"{hi:g}{')' if hi_open else ']'}, not {tab[key]!r}")
            own[key] = v
        merged = dict(base, **own)
        if not merged["vmin"] < merged["vmax"]:
            raise err(where, f"vmin must be below vmax, not vmin = {merged['vmin']!r}, vmax = "
                             f"{merged['vmax']!r}")
        out.append(own)
    return tuple(out)


def pi_channels(fuzzypi) -> tuple | None:
    """The resolved kp, ki, ymax, vmin, vmax of each channel of a ``[fuzzypi]`` table with
    ``[[fuzzypi.channels]]`` entries (each entry over the table's values), or None without
    entries."""
    if not fuzzypi or not fuzzypi.get("channels"):
        return None
    base = {k: fuzzypi[k] for k in PI_KEYS}
    return tuple(dict(base, **own) for own in fuzzypi["channels"])


def _int_field(err, key, v, lo, hi, flag):
    if isinstance(v, bool) or not isinstance(v, int):
        hint = " (write it without quotes)" if isinstance(v, str) else ""
        raise err(key, f"must be an integer in [{lo}, {hi}], not {_what(v)}{hint}")
    if not lo <= v <= hi:
        raise err(key, f"must be in [{lo}, {hi}], not {v}" + (f" ({flag})" if flag else ""))
    return v


def _from_data(data: dict, source: str, n=None, t=None) -> FuzzySystem:
    err = _Err(source)
    if "version" not in data:
        raise err("version", "missing: a v2 spec starts with version = 2 (files without it "
                             "are v1, golden.spec)")
    if data["version"] != VERSION or isinstance(data["version"], bool):
        raise err("version", f"must be {VERSION} (the only version of this schema; v1 files "
                             f"have no version key), not {_what(data['version'])}")
    _unknown(err, "", data, _TOP_KEYS)
    flags = {"n": "--n" if n is not None else "", "t": "--t" if t is not None else ""}
    vals = {}
    for key, given, (lo, hi) in (("n", n, N_RANGE), ("t", t, T_RANGE)):
        if given is None and key not in data:
            raise err(key, f"missing: give {key} = <{lo}..{hi}> in the file or as --{key}")
        vals[key] = _int_field(err, key, data[key] if given is None else given, lo, hi,
                               flags[key])
    name = ""
    if "name" in data:
        if not isinstance(data["name"], str):
            raise err("name", f"must be a string, not {_what(data['name'])}")
        name = data["name"]
    tnorm = data.get("tnorm", "min")
    if tnorm not in TNORMS:
        raise err("tnorm", f"must be one of {', '.join(TNORMS)}, not {_what(tnorm)}")
    defuzz = data.get("defuzz", "wtaver")
    if defuzz not in DEFUZZ:
        raise err("defuzz", f"must be one of {', '.join(DEFUZZ)}, not {_what(defuzz)}")
    for key, header in (("inputs", "inputs"), ("outputs", "outputs"), ("rules", "rules")):
        if key == "rules" and "grid" in data and key not in data:
            continue
        if key not in data:
            extra = " (or a [grid])" if key == "rules" else ""
            raise err(key, f"missing: a v2 spec needs [[{header}]] tables{extra}")
        _table_array(err, key, data[key], header=header)
    if not K_RANGE[0] <= len(data["inputs"]) <= K_RANGE[1]:
        raise err("inputs", f"a system has {K_RANGE[0]}..{K_RANGE[1]} inputs, not "
                            f"{len(data['inputs'])}")
    if not data["outputs"]:
        raise err("outputs", "a system needs at least one output")
    if not data.get("rules") and "grid" not in data:
        raise err("rules", "a system needs at least one rule")
    inputs = [_load_input(err, f"inputs[{i}]", tab, vals["t"])
              for i, tab in enumerate(data["inputs"])]
    outputs = [_load_output(err, f"outputs[{o}]", tab) for o, tab in enumerate(data["outputs"])]
    seen = {}
    for where, v in ([(f"inputs[{i}].name", v) for i, v in enumerate(inputs)]
                     + [(f"outputs[{o}].name", v) for o, v in enumerate(outputs)]):
        if v.name in seen:
            raise err(where, f"the name {v.name!r} is already used ({seen[v.name]}); input and "
                             f"output names must be unique")
        seen[v.name] = where
    for where, v in [(f"outputs[{o}].name", v) for o, v in enumerate(outputs)]:
        if v.name.endswith("_int") and v.name[:-4] in seen:
            raise err(where, f"{v.name!r} would clash with the CSV column of "
                             f"{v.name[:-4]!r}; choose another name")
    rules = _load_grid(err, data["grid"], inputs, outputs) if "grid" in data else []
    rules += [_load_rule(err, f"rules[{r}]", tab, inputs, outputs)
              for r, tab in enumerate(data.get("rules", ()))]
    for o, out in enumerate(outputs):
        if all(r.consequents[o] is None for r in rules):
            raise err(f"outputs[{o}]", f"no rule drives output {out.name!r} (name it in some "
                                       f"rule's then)")
    fuzzypi = _load_fuzzypi(err, data["fuzzypi"]) if "fuzzypi" in data else None
    try:
        system = FuzzySystem(n=vals["n"], t=vals["t"], inputs=tuple(inputs),
                             outputs=tuple(outputs), rules=tuple(rules), tnorm=tnorm,
                             defuzz=defuzz, name=name, fuzzypi=fuzzypi)
    except ValueError as exc:       # not expected: everything above is checked already
        raise err("", str(exc)) from None
    # coverage warnings, the outputs' resolution (golden.general.checks)
    return check_system(system, source, stacklevel=4)


def is_v2(path) -> bool:
    """True when the TOML file at ``path`` has a ``version`` key (a v2 spec; v1 files have
    none). ValueError if the file cannot be read or is not TOML."""
    return "version" in read_toml(path)


def load_system(path, *, n: int | None = None, t: int | None = None) -> FuzzySystem:
    """Read a v2 spec; ``n``/``t`` override the file's values."""
    return _from_data(read_toml(path), str(path), n, t)


def loads_system(text: str, *, source: str = "", n: int | None = None,
                 t: int | None = None) -> FuzzySystem:
    """:func:`load_system` on TOML text; ``source`` names it in messages."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        where = f"{source}: " if source else ""
        raise ValueError(f"{where}not valid TOML: {exc}") from None
    return _from_data(data, source, n, t)


# -- writing ------------------------------------------------------------------------------

def _s(v: str) -> str:
    return json.dumps(v, ensure_ascii=False)


def _f(v: float) -> str:
    return repr(float(v))


def _list(vals) -> str:
    return "[" + ", ".join(_f(v) for v in vals) + "]"


def to_toml(system: FuzzySystem) -> str:
    """The v2 TOML text of ``system``; :func:`loads_system` reads it back to an equal system
    (and the same ``fuzzypi``). Deterministic: the same system gives the same bytes."""
    lines = [f"version = {VERSION}"]
    if system.name:
        lines.append(f"name = {_s(system.name)}")
    lines += [f"n = {system.n}", f"t = {system.t}", f"tnorm = {_s(system.tnorm)}",
              f"defuzz = {_s(system.defuzz)}", ""]
    for inp in system.inputs:
        lines += ["[[inputs]]", f"name = {_s(inp.name)}", f"range = {_list((inp.lo, inp.hi))}"]
        if inp.center is not None:
            lines.append(f"center = {_f(inp.center)}")
        if inp.scale is not None:
            lines.append(f"scale = {_f(inp.scale)}")
        lines.append("")
        for m in inp.mfs:
            key = "points" if m.piecewise else "params"
            lines += ["[[inputs.mfs]]", f"name = {_s(m.name)}", f"kind = {_s(m.kind)}",
                      f"{key} = {_list(m.params)}", ""]
    for out in system.outputs:
        lines += ["[[outputs]]", f"name = {_s(out.name)}", f"range = {_list((out.lo, out.hi))}"]
        if out.center is not None:
            lines.append(f"center = {_f(out.center)}")
        if out.scale is not None:
            lines.append(f"scale = {_f(out.scale)}")
        lines.append("")
    for r in system.rules:
        ante = []
        for i, (a, neg) in enumerate(zip(r.antecedents, r.negated)):
            if a is None:
                ante.append('"*"')
            else:
                name = system.inputs[i].mfs[a].name
                ante.append(_s(f"not {name}" if neg else name))
        then = []
        for out, c in zip(system.outputs, r.consequents):
            if c is None:
                continue
            value = _f(c[-1]) if not any(c[:-1]) else _list(c)
            then.append(f"{out.name} = {value}")
        lines += ["[[rules]]", f"if = [{', '.join(ante)}]"]
        if r.connective != "and":
            lines.append(f"connective = {_s(r.connective)}")
        if r.weight != 1.0:
            lines.append(f"weight = {_f(r.weight)}")
        lines += [f"then = {{ {', '.join(then)} }}", ""]
    if system.fuzzypi is not None:
        lines.append("[fuzzypi]")
        lines += [f"{k} = {_f(system.fuzzypi[k])}" for k in PI_KEYS]
        lines.append("")
        for own in system.fuzzypi.get("channels") or ():
            lines.append("[[fuzzypi.channels]]")
            lines += [f"{k} = {_f(own[k])}" for k in PI_KEYS if k in own]
            lines.append("")
    return "\n".join(lines).rstrip("\n") + "\n"
