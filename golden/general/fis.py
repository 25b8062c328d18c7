"""MATLAB ``.fis`` files (the text format of ``writeFIS``/``writefis``) -> :class:`FuzzySystem`.

Our own parser of the Takagi-Sugeno subset (the package stays BSD; pyfuzzylite is a test-only
oracle). Sections and keys (``%`` and ``#`` start a comment):

- ``[System]``: ``Name``, ``Type='sugeno'``, ``Version``, ``NumInputs``, ``NumOutputs``,
  ``NumRules``, ``AndMethod`` ``'min'|'prod'``, ``OrMethod`` ``'max'`` (any other only matters,
  and is refused, when a rule uses OR), ``ImpMethod``, ``AggMethod`` (MATLAB's Sugeno inference
  always multiplies and sums; ``prod``/``sum`` are taken, ``min``/``max``/``probor`` are taken
  with a warning that MATLAB ignores them, other names are refused), ``DefuzzMethod``
  ``'wtaver'|'wtsum'`` (and ``DisableStructuralChecks``, a flag of MATLAB's editor: ignored).
- ``[Input1]`` ..: ``Name``, ``Range=[lo hi]``, ``NumMFs``, ``MF1='name':'trimf',[a b c]`` ...
  with trimf, trapmf, gaussmf, gauss2mf, gbellmf, sigmf, dsigmf, psigmf, zmf, smf, pimf,
  linsmf, linzmf (MF kinds tri, trap, gauss, gauss2, gbell, sig, dsig, psig, z, s, pi, lt, rt;
  parameters in MATLAB's order, degenerate trimf/trapmf points kept as given: vertical edges),
  and fuzzylite's rampmf [start end] (the ``.fis`` files fuzzylite writes: ``lt`` rising
  for start < end, ``rt`` falling for start > end).
- ``[Output1]`` ..: ``Name``, ``Range`` (a degenerate ``[p p]`` is ignored with a warning: the
  range around p that holds every consequent), ``NumMFs``, ``MF1='name':'constant',[c]`` or
  ``'linear',[a1 ... ak c]``.
- ``[Rules]``: one rule a line, ``i1 ... ik, o1 ... om (w) : c``; ``0`` don't care, ``-j`` not
  MF j, ``c`` 1 = and, 2 = or.

MATLAB's semantics, kept exactly (``fisEvaluate`` of MATLAB's C engine, also the documented
Sugeno inference): a don't-care antecedent is left out of the rule's AND/OR; the firing
strength is multiplied by the weight; **an output index 0 in a rule's consequent gives that
rule's output value 0 for that output, while its firing strength still counts in the weight sum
of every output** -- so it is imported as the constant consequent 0 (not as "the rule does not
drive the output", which would change every wtaver output the rule fires on); when no rule
fires, every output is the middle of its range. A rule of weight 0, or an OR rule whose
antecedents are all don't care, never fires in MATLAB: it is left out with a warning.

Anything the hardware cannot do (Mamdani or type-2 systems, custom functions, probor OR,
negated consequents, linguistic hedges, MF types we lack) is a :class:`ImportFailure`
(a ``ValueError``) of one line naming the construct and ``file:line``.
"""

from __future__ import annotations

import re
import warnings

from golden.spec import SpecWarning

from .import_common import (ImportFailure, fail, make_system, number, output_range, port_name,
                            ramp, read_lines, resolution)
from .smooth import check_mf
from .system import MF, Input, Output, Rule

__all__ = ["load_fis", "parse_fis", "FIS_MF_KINDS", "ImportFailure"]

#: MATLAB's MF type -> our MF kind (same parameter order).
FIS_MF_KINDS = {
    "trimf": "tri", "trapmf": "trap", "gaussmf": "gauss", "gauss2mf": "gauss2",
    "gbellmf": "gbell", "sigmf": "sig", "dsigmf": "dsig", "psigmf": "psig", "zmf": "z",
    "smf": "s", "pimf": "pi", "linsmf": "lt", "linzmf": "rt",
}

_SYSTEM_KEYS = ("Name", "Type", "Version", "NumInputs", "NumOutputs", "NumRules", "AndMethod",
                "OrMethod", "ImpMethod", "AggMethod", "DefuzzMethod",
                "DisableStructuralChecks")   # the last: a checking flag of sugfis, no meaning
_VAR_KEYS = ("Name", "Range", "NumMFs")
_SECTION = re.compile(r"^\[\s*([A-Za-z]+)(\d*)\s*\]$")
_KEY = re.compile(r"^([A-Za-z][A-Za-z0-9_]*)\s*=\s*(.*)$")
_MF = re.compile(r"^'([^']*)'\s*:\s*'([^']*)'\s*,\s*\[([^\]]*)\]$")
_RULE = re.compile(r"^(?P<ants>[^,(:]*),(?P<cons>[^(:]*)\((?P<w>[^)]*)\)\s*:\s*(?P<c>\S+)$")


def load_fis(path, *, n=None, t=None):
    """The :class:`FuzzySystem` of a MATLAB ``.fis`` file at resolution ``n``, ``t`` (default
    :data:`~golden.general.import_common.DEFAULT_N`, ``DEFAULT_T``)."""
    return parse_fis(read_lines(path), path=path, n=n, t=t)


def _strip(line: str) -> str:
    """The line without its comment (``%`` or ``#`` outside quotes) and outer blanks."""
    quoted = False
    for i, ch in enumerate(line):
        if ch == "'":
            quoted = not quoted
        elif ch in "%#" and not quoted:
            return line[:i].strip()
    return line.strip()


def _string(value, path, line, key):
    m = re.fullmatch(r"'([^']*)'", value)
    if not m:
        fail(path, line, f"{key}={value}: expected a quoted string")
    return m.group(1)


def _int(value, line, *, key, path, lo=0):
    try:
        v = int(value)
    except ValueError:
        fail(path, line, f"{key}={value}: expected an integer")
    if v < lo:
        fail(path, line, f"{key}={value}: must be >= {lo}")
    return v


def _vector(text, path, line, what):
    items = [s for s in re.split(r"[\s,;]+", text.strip()) if s]
    return tuple(number(s, path, line, what) for s in items)


def _sections(lines, path):
    """[(name, index, header line, {key: (value, line)} or [(rule text, line)])]."""
    sections = []
    current = None
    for lineno, raw in enumerate(lines, 1):
        text = _strip(raw)
        if not text:
            continue
        m = _SECTION.match(text)
        if m:
            name, index = m.group(1), m.group(2)
            if name not in ("System", "Input", "Output", "Rules"):
                fail(path, lineno, f"section [{name}{index}] is not one of [System], "
                                   "[InputK], [OutputK], [Rules]")
            if (name in ("Input", "Output")) != bool(index):
                fail(path, lineno, f"section [{name}{index}]: expected [System], [Input1].., "
                                   "[Output1].., [Rules]")
            current = (name, int(index) if index else 0, lineno,
                       [] if name == "Rules" else {})
            sections.append(current)
            continue
        if current is None:
            fail(path, lineno, f"{text!r} before the first section ([System])")
        if current[0] == "Rules":
            current[3].append((text, lineno))
            continue
        m = _KEY.match(text)
        if not m:
            fail(path, lineno, f"{text!r}: expected KEY=VALUE")
        key, value = m.group(1), m.group(2).strip()
        if key in current[3]:
            fail(path, lineno, f"{key} given twice in [{current[0]}{current[1] or ''}] "
                               f"(first at line {current[3][key][1]})")
        current[3][key] = (value, lineno)
    return sections


def _require(keys, key, path, header, section):
    if key not in keys:
        fail(path, header, f"[{section}] has no {key}")
    return keys[key]


def _variable(kind, index, header, keys, path):
    """(name, lo, hi, [(mf name, type, params, line)]) of an [InputJ]/[OutputJ] section."""
    section = f"{kind}{index}"
    for key, (value, line) in keys.items():
        if key not in _VAR_KEYS and not re.fullmatch(r"MF\d+", key):
            fail(path, line, f"[{section}] key {key} is not one of Name, Range, NumMFs, MFj"
                 + (" (a type-2 FIS?)" if "Lower" in key or "Upper" in key else ""))
    value, line = _require(keys, "Name", path, header, section)
    name = _string(value, path, line, "Name")
    value, line = _require(keys, "Range", path, header, section)
    m = re.fullmatch(r"\[([^\]]*)\]", value)
    rng = _vector(m.group(1), path, line, "Range") if m else ()
    if len(rng) != 2:
        fail(path, line, f"Range={value}: expected [lo hi]")
    value, line = _require(keys, "NumMFs", path, header, section)
    nmf = _int(value, line, key="NumMFs", path=path)
    mfs = []
    for j in range(1, nmf + 1):
        value, line = _require(keys, f"MF{j}", path, header, section)
        m = _MF.match(value)
        if not m:
            fail(path, line, f"MF{j}={value}: expected 'name':'type',[parameters]")
        mfs.append((m.group(1), m.group(2), _vector(m.group(3), path, line, f"MF{j}"), line))
    extra = sorted(int(key[2:]) for key in keys if re.fullmatch(r"MF\d+", key)
                   and not 1 <= int(key[2:]) <= nmf)
    if extra:
        fail(path, keys[f"MF{extra[0]}"][1], f"MF{extra[0]} beyond NumMFs={nmf}")
    return name, rng[0], rng[1], mfs


def _input(index, header, keys, path, k):
    name, lo, hi, mfs = _variable("Input", index, header, keys, path)
    name = port_name(name, path, keys["Name"][1], "input")
    out = []
    for mf_name, mf_type, params, line in mfs:
        kind = FIS_MF_KINDS.get(mf_type)
        if kind is None and mf_type != "rampmf":
            fail(path, line, f"input {name!r} MF {mf_name!r}: type {mf_type!r} is not supported "
                             f"(supported: {', '.join(FIS_MF_KINDS)}, rampmf; custom MF "
                             "functions cannot be built)")
        try:
            if mf_type == "rampmf":         # fuzzylite's Ramp [start end]: a shoulder
                if len(params) != 2:
                    raise ValueError(f"needs 2 parameters [start end], not {len(params)}")
                kind, params = ramp(params)
            out.append(check_mf(MF(port_name(mf_name, path, line, "MF"), kind, params)))
        except ValueError as exc:
            fail(path, line, f"input {name!r}: {mf_type} {list(params)}: {exc}")
    try:
        return Input(name, lo, hi, tuple(out))
    except ValueError as exc:
        fail(path, header, str(exc))


def _output(index, header, keys, path, k, degenerate):
    name, lo, hi, mfs = _variable("Output", index, header, keys, path)
    name = port_name(name, path, keys["Name"][1], "output")
    # Range=[p p]: MATLAB's Sugeno evaluation does not read it (import_common.output_range)
    lo, hi = output_range(lo, hi, index - 1, keys["Range"][1], degenerate)
    consequents = []
    for mf_name, mf_type, params, line in mfs:
        if mf_type == "constant":
            if len(params) == 1:
                consequents.append((0.0,) * k + params)
            elif len(params) == k + 1 and not any(params[:k]):
                consequents.append(params)
            else:
                fail(path, line, f"output {name!r} MF {mf_name!r}: constant needs [c], not "
                                 f"{list(params)}")
        elif mf_type == "linear":
            if len(params) != k + 1:
                fail(path, line, f"output {name!r} MF {mf_name!r}: linear needs NumInputs + 1 = "
                                 f"{k + 1} numbers [a1 ... a{k} c], not {len(params)}")
            consequents.append(params)
        else:
            fail(path, line, f"output {name!r} MF {mf_name!r}: type {mf_type!r} is not a "
                             "Takagi-Sugeno output (constant or linear)")
    try:
        return Output(name, lo, hi), consequents
    except ValueError as exc:
        fail(path, header, str(exc))


def _index(token, path, line, what):
    v = number(token, path, line, what)
    if v != int(v):
        fail(path, line, f"{what} {token}: linguistic hedges (fractional indices) are not "
                         "supported")
    return int(v)


def _rule(text, line, path, inputs, outputs, cons):
    m = _RULE.match(text)
    if not m:
        fail(path, line, f"rule {text!r}: expected 'i1 ... ik, o1 ... om (weight) : 1|2'")
    ants = m.group("ants").split()
    outs = m.group("cons").split()
    k, n_out = len(inputs), len(outputs)
    if len(ants) != k:
        fail(path, line, f"rule {text!r}: {len(ants)} antecedents for NumInputs={k}")
    if len(outs) != n_out:
        fail(path, line, f"rule {text!r}: {len(outs)} consequents for NumOutputs={n_out}")
    antecedents, negated = [], []
    for i, tok in enumerate(ants):
        j = _index(tok, path, line, f"input {inputs[i].name!r} MF index")
        if abs(j) > len(inputs[i].mfs):
            fail(path, line, f"rule: input {inputs[i].name!r} has {len(inputs[i].mfs)} MFs, "
                             f"not MF {abs(j)}")
        antecedents.append(None if j == 0 else abs(j) - 1)
        negated.append(j < 0)
    consequents = []
    for o, tok in enumerate(outs):
        j = _index(tok, path, line, f"output {outputs[o].name!r} MF index")
        if j < 0:
            fail(path, line, f"rule: negated consequent {j} for output {outputs[o].name!r} is "
                             "not supported (a Takagi-Sugeno output is a function, not a set)")
        if j > len(cons[o]):
            fail(path, line, f"rule: output {outputs[o].name!r} has {len(cons[o])} MFs, not "
                             f"MF {j}")
        # MATLAB: index 0 -> rule output 0, firing strength still in the weight sum
        consequents.append((0.0,) * (k + 1) if j == 0 else cons[o][j - 1])
    w = number(m.group("w").strip(), path, line, "rule weight")
    if not 0.0 <= w <= 1.0:
        fail(path, line, f"rule weight {w:g} must be in [0, 1]")
    c = m.group("c")
    if c not in ("1", "2"):
        fail(path, line, f"rule connective {c!r}: expected 1 (and) or 2 (or)")
    connective = "and" if c == "1" else "or"
    if w == 0.0:
        warnings.warn(f"{_loc(path, line)}: rule of weight 0 never fires; left out",
                      SpecWarning, stacklevel=4)
        return None
    if connective == "or" and all(a is None for a in antecedents):
        warnings.warn(f"{_loc(path, line)}: OR rule with every antecedent don't care never "
                      "fires in MATLAB; left out", SpecWarning, stacklevel=4)
        return None
    return Rule(tuple(antecedents), tuple(consequents), tuple(negated), connective, w)


def _loc(path, line):
    from .import_common import where

    return where(path, line)


def _method(keys, key, path, header, *, default=None):
    if key not in keys:
        if default is not None:
            return default, header
        fail(path, header, f"[System] has no {key}")
    value, line = keys[key]
    return _string(value, path, line, key), line


def parse_fis(lines, *, path=None, n=None, t=None):
    """The :class:`FuzzySystem` of the lines of a ``.fis`` file (``path`` names it in errors)."""
    n, t = resolution(n, t)
    sections = _sections(lines, path)
    systems = [s for s in sections if s[0] == "System"]
    if len(systems) != 1:
        fail(path, systems[1][2] if systems else None,
             "a .fis file has exactly one [System] section")
    _, _, sys_line, keys = systems[0]
    for key, (value, line) in keys.items():
        if key not in _SYSTEM_KEYS:
            hint = " (a type-2 FIS is not supported)" if key == "TypeReductionMethod" else ""
            fail(path, line, f"[System] key {key} is not one of {', '.join(_SYSTEM_KEYS)}{hint}")
    name = _string(keys["Name"][0], path, keys["Name"][1], "Name") if "Name" in keys else ""
    ftype, line = _method(keys, "Type", path, sys_line)
    if ftype != "sugeno":
        what = ("a Mamdani system" if ftype == "mamdani" else f"a system of type {ftype!r}")
        fail(path, line, f"Type='{ftype}': {what} cannot be built; the hardware is a "
                         "Takagi-Sugeno (Type='sugeno') machine")
    k = _int(*_require(keys, "NumInputs", path, sys_line, "System"), key="NumInputs",
              path=path, lo=1)
    m_out = _int(*_require(keys, "NumOutputs", path, sys_line, "System"), key="NumOutputs",
                  path=path, lo=1)
    n_rules = _int(*_require(keys, "NumRules", path, sys_line, "System"), key="NumRules",
                    path=path, lo=1)
    and_m, and_line = _method(keys, "AndMethod", path, sys_line)
    or_m, or_line = _method(keys, "OrMethod", path, sys_line)
    for key, good, ignored in (("ImpMethod", "prod", ("min",)),
                               ("AggMethod", "sum", ("max", "probor"))):
        if key not in keys:
            continue
        value, line = _method(keys, key, path, sys_line)
        if value == good:
            continue
        if value in ignored:
            warnings.warn(f"{_loc(path, line)}: {key}='{value}' is ignored, as MATLAB's Sugeno "
                          f"inference ignores it (it always uses '{good}')", SpecWarning,
                          stacklevel=3)
            continue
        fail(path, line, f"{key}='{value}' is not supported (a Sugeno system uses '{good}'; "
                         "custom functions cannot be built)")
    defuzz, line = _method(keys, "DefuzzMethod", path, sys_line)
    if defuzz not in ("wtaver", "wtsum"):
        fail(path, line, f"DefuzzMethod='{defuzz}' is not supported (wtaver or wtsum)")

    def numbered(kind, count):
        found = {s[1]: s for s in sections if s[0] == kind}
        for idx, s in sorted(found.items()):
            if not 1 <= idx <= count:
                fail(path, s[2], f"[{kind}{idx}] beyond Num{kind}s={count}")
        dup = [s for s in sections if s[0] == kind]
        if len(dup) != len(found):
            seen = set()
            for s in dup:
                if s[1] in seen:
                    fail(path, s[2], f"[{kind}{s[1]}] given twice")
                seen.add(s[1])
        for idx in range(1, count + 1):
            if idx not in found:
                fail(path, sys_line, f"Num{kind}s={count} but there is no [{kind}{idx}]")
        return [found[idx] for idx in range(1, count + 1)]

    inputs = [_input(s[1], s[2], s[3], path, k) for s in numbered("Input", k)]
    degenerate = {}
    outs = [_output(s[1], s[2], s[3], path, k, degenerate) for s in numbered("Output", m_out)]
    outputs = [o for o, _ in outs]
    cons = [c for _, c in outs]
    rule_sections = [s for s in sections if s[0] == "Rules"]
    if len(rule_sections) != 1:
        fail(path, rule_sections[1][2] if rule_sections else None,
             "a .fis file has exactly one [Rules] section")
    rule_lines = rule_sections[0][3]
    if len(rule_lines) != n_rules:
        fail(path, rule_sections[0][2], f"NumRules={n_rules} but [Rules] has "
                                        f"{len(rule_lines)} rules")
    rules, rule_at = [], []
    for text, line in rule_lines:
        r = _rule(text, line, path, inputs, outputs, cons)
        if r is not None:
            rules.append(r)
            rule_at.append(line)
    if not rules:
        fail(path, rule_sections[0][2], "no rule can fire (every rule has weight 0)")
    uses_and = [ln for r, ln in zip(rules, rule_at)
                if r.connective == "and" and sum(a is not None for a in r.antecedents) > 1]
    uses_or = [ln for r, ln in zip(rules, rule_at)
               if r.connective == "or" and sum(a is not None for a in r.antecedents) > 1]
    if and_m not in ("min", "prod"):
        if uses_and:
            fail(path, and_line, f"AndMethod='{and_m}' (used by the rule at line {uses_and[0]}) "
                                 "is not supported: min or prod")
        and_m = "min"
    if or_m != "max" and uses_or:
        fail(path, or_line, f"OrMethod='{or_m}' (used by the rule at line {uses_or[0]}) is not "
                            "supported: max")
    # a one-antecedent OR rule is the same rule with AND
    rules = [Rule(r.antecedents, r.consequents, r.negated, "and", r.weight)
             if r.connective == "or" and sum(a is not None for a in r.antecedents) <= 1 else r
             for r in rules]
    return make_system(path, sys_line, n=n, t=t, inputs=tuple(inputs), outputs=tuple(outputs),
                       rules=tuple(rules), tnorm=and_m, defuzz=defuzz, name=name,
                       degenerate=degenerate)


