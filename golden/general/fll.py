"""fuzzylite ``.fll`` files (the FuzzyLite Language) -> :class:`FuzzySystem`.

Our own parser of the Takagi-Sugeno subset (the package stays BSD; pyfuzzylite is a test-only
oracle). ``#`` starts a comment; each line is ``key: value``:

- ``Engine: NAME``, ``description: ...``.
- ``InputVariable: NAME`` with ``enabled: true``, ``range: lo hi``, ``lock-range`` (either:
  the hardware takes inputs in the range only), ``term: NAME KIND parameters [height 1]``.
  Kinds, converted to our MF kinds and MATLAB's parameter order: Triangle (tri), Trapezoid
  (trap), Rectangle (trap with vertical edges), Ramp (``lt`` rising, ``rt`` falling),
  Gaussian mean sd (gauss sd mean), GaussianProduct ma sa mb sb (gauss2 sa ma sb mb),
  Bell center width slope (gbell width slope center), Sigmoid inflection slope (sig slope
  inflection), SigmoidDifference / SigmoidProduct left rising falling right (dsig / psig
  rising left falling right), ZShape (z), SShape (s), PiShape (pi).
- ``OutputVariable: NAME`` with ``enabled: true``, ``range: lo hi``, ``lock-range: false``,
  ``aggregation: none`` (or UnboundedSum: the same), ``defuzzifier: WeightedAverage`` (wtaver)
  or ``WeightedSum`` (wtsum), optionally with ``TakagiSugeno`` or ``Automatic``,
  ``default``, ``lock-previous: false``, ``term: NAME Constant c`` or ``Linear a1 ... ak [c]``.
- ``RuleBlock: [NAME]`` with ``enabled``, ``conjunction: Minimum|AlgebraicProduct|none``,
  ``disjunction: Maximum|none``, ``implication`` (unused by a Takagi-Sugeno output),
  ``activation: General``, ``rule: if x is A and y is not B then z is C and w is D with 0.5``.

Semantics, fuzzylite's and the hardware's: a rule's degree is its weight times its antecedent
(``not``: 1 - mu); an output's value is the weighted average (or sum) of the consequents of the
rules that name it (a rule that does not name an output does not drive it). When no rule of an
output fires, fuzzylite gives the output's ``default`` (usually nan) and, with
``lock-previous``, the previous value; the hardware gives the middle of the range (MATLAB's
rule, docs/numerics.md section 4) -- a numeric ``default`` other than the middle warns.

Anything else (hedges other than ``not``, parentheses, a rule mixing and/or, a variable twice in
one antecedent, other terms, T-norms, S-norms, defuzzifiers, activations, ``lock-range: true``
on an output, ``lock-previous: true``, a height other than 1, disabled variables) is a
:class:`ImportFailure` (a ``ValueError``) of one line naming the construct and ``file:line``.
"""

from __future__ import annotations

import math
import warnings

from golden.spec import SpecWarning

from .import_common import (ImportFailure, fail, make_system, number, output_range, port_name,
                            ramp, read_lines, resolution, where)
from .smooth import check_mf
from .system import MF, Input, Output, Rule

__all__ = ["load_fll", "parse_fll", "FLL_TERMS", "ImportFailure"]


#: fuzzylite term -> (number of parameters, function of them -> (our kind, MATLAB's order)).
FLL_TERMS = {
    "Triangle": (3, lambda p: ("tri", p)),
    "Trapezoid": (4, lambda p: ("trap", p)),
    "Rectangle": (2, lambda p: ("trap", (p[0], p[0], p[1], p[1]))),
    "Ramp": (2, ramp),
    "Gaussian": (2, lambda p: ("gauss", (p[1], p[0]))),
    "GaussianProduct": (4, lambda p: ("gauss2", (p[1], p[0], p[3], p[2]))),
    "Bell": (3, lambda p: ("gbell", (p[1], p[2], p[0]))),
    "Sigmoid": (2, lambda p: ("sig", (p[1], p[0]))),
    "SigmoidDifference": (4, lambda p: ("dsig", (p[1], p[0], p[2], p[3]))),
    "SigmoidProduct": (4, lambda p: ("psig", (p[1], p[0], p[2], p[3]))),
    "ZShape": (2, lambda p: ("z", p)),
    "SShape": (2, lambda p: ("s", p)),
    "PiShape": (4, lambda p: ("pi", p)),
}

_TNORMS = {"Minimum": "min", "AlgebraicProduct": "prod"}


class _Var:
    def __init__(self, kind, name, line):
        self.kind, self.name, self.line = kind, name, line
        self.props = {}
        self.terms = []          # (name, kind, params text, line)


class _Block:
    def __init__(self, name, line):
        self.name, self.line = name, line
        self.props = {}
        self.rules = []          # (text, line)


def load_fll(path, *, n=None, t=None):
    """The :class:`FuzzySystem` of a fuzzylite ``.fll`` file at resolution ``n``, ``t``
    (default :data:`~golden.general.import_common.DEFAULT_N`, ``DEFAULT_T``)."""
    return parse_fll(read_lines(path), path=path, n=n, t=t)


def _sections(lines, path):
    engine = [""]
    variables, blocks = [], []
    current = None
    for lineno, raw in enumerate(lines, 1):
        text = raw.split("#", 1)[0].strip()
        if not text:
            continue
        key, sep, value = text.partition(":")
        key, value = key.strip(), value.strip()
        if not sep:
            fail(path, lineno, f"{text!r}: expected 'key: value'")
        if key == "Engine":
            engine[0] = value
            current = None
        elif key in ("InputVariable", "OutputVariable"):
            if not value:
                fail(path, lineno, f"{key} without a name")
            current = _Var(key, value, lineno)
            variables.append(current)
        elif key == "RuleBlock":
            current = _Block(value, lineno)
            blocks.append(current)
        elif key == "description":
            continue
        elif current is None:
            fail(path, lineno, f"{key!r} outside a variable or rule block")
        elif key == "term" and isinstance(current, _Var):
            parts = value.split(None, 2)
            if len(parts) < 2:
                fail(path, lineno, f"term {value!r}: expected 'NAME KIND parameters'")
            current.terms.append((parts[0], parts[1], parts[2] if len(parts) > 2 else "",
                                  lineno))
        elif key == "rule" and isinstance(current, _Block):
            current.rules.append((value, lineno))
        else:
            if key in current.props:
                fail(path, lineno, f"{key} given twice (first at line {current.props[key][1]})")
            current.props[key] = (value, lineno)
    return engine[0], variables, blocks


_INPUT_KEYS = ("enabled", "range", "lock-range")
_OUTPUT_KEYS = ("enabled", "range", "lock-range", "aggregation", "defuzzifier", "default",
                "lock-previous")
_BLOCK_KEYS = ("enabled", "conjunction", "disjunction", "implication", "activation")


def _check_keys(obj, allowed, path):
    for key, (value, line) in obj.props.items():
        if key not in allowed:
            fail(path, line, f"{obj.__class__.__name__.strip('_')} {obj.name!r}: "
                             f"'{key}' is not supported (expected {', '.join(allowed)})")


def _enabled(obj, path):
    value, line = obj.props.get("enabled", ("true", obj.line))
    if value not in ("true", "false"):
        fail(path, line, f"enabled: {value!r}: expected true or false")
    return value == "true"


def _range(var, path):
    if "range" not in var.props:
        fail(path, var.line, f"{var.kind} {var.name!r} has no range")
    value, line = var.props["range"]
    parts = value.split()
    if len(parts) != 2:
        fail(path, line, f"range: {value!r}: expected 'lo hi'")
    return number(parts[0], path, line, "range"), number(parts[1], path, line, "range"), line


def _numbers(text, path, line, what):
    return tuple(number(s, path, line, what) for s in text.split())


def _input(var, path):
    _check_keys(var, _INPUT_KEYS, path)
    if not _enabled(var, path):
        fail(path, var.props["enabled"][1], f"input {var.name!r}: a disabled input variable "
                                            "is not supported")
    lo, hi, _ = _range(var, path)
    mfs = []
    for name, kind, params, line in var.terms:
        if kind not in FLL_TERMS:
            fail(path, line, f"input {var.name!r} term {name!r}: {kind} is not supported "
                             f"(supported: {', '.join(FLL_TERMS)})")
        need, convert = FLL_TERMS[kind]
        p = _numbers(params, path, line, f"term {name!r}")
        if len(p) == need + 1:
            if p[-1] != 1.0:
                fail(path, line, f"input {var.name!r} term {name!r}: height {p[-1]:g} is not "
                                 "supported (only 1)")
            p = p[:-1]
        if len(p) != need:
            fail(path, line, f"input {var.name!r} term {name!r}: {kind} needs {need} "
                             f"parameters (or {need + 1} with the height), not {len(p)}")
        try:
            our_kind, our_params = convert(p)
            mfs.append(check_mf(MF(port_name(name, path, line, "MF"), our_kind, our_params)))
        except ValueError as exc:
            fail(path, line, f"input {var.name!r} term {name!r} {kind} {list(p)}: {exc}")
    try:
        return Input(port_name(var.name, path, var.line, "input"), lo, hi, tuple(mfs))
    except ValueError as exc:
        fail(path, var.line, str(exc))


def _output(var, path, k, index, degenerate):
    """(Output, {term name: (a_1 .. a_k, c)}, defuzz, line of the defuzzifier, aggregation
    (None when it sums, else (name, line))); a degenerate range recorded in ``degenerate``
    (:func:`golden.general.import_common.output_range`)."""
    _check_keys(var, _OUTPUT_KEYS, path)
    if not _enabled(var, path):
        fail(path, var.props["enabled"][1], f"output {var.name!r}: a disabled output variable "
                                            "is not supported")
    lo, hi, rline = _range(var, path)
    value, line = var.props.get("lock-range", ("false", var.line))
    if value != "false":
        fail(path, line, f"output {var.name!r}: lock-range: {value} (fuzzylite clamps the "
                         "output to its range) is not supported; a Takagi-Sugeno output is not "
                         "clamped")
    value, line = var.props.get("lock-previous", ("false", var.line))
    if value != "false":
        fail(path, line, f"output {var.name!r}: lock-previous: {value} (the previous output "
                         "when no rule fires) is not supported: the hardware has no memory")
    if "defuzzifier" not in var.props:
        fail(path, var.line, f"output {var.name!r} has no defuzzifier")
    value, dline = var.props["defuzzifier"]
    parts = value.split()
    kinds = {"WeightedAverage": "wtaver", "WeightedSum": "wtsum"}
    if not parts or parts[0] not in kinds or len(parts) > 2 or (
            len(parts) == 2 and parts[1] not in ("TakagiSugeno", "Automatic")):
        mamdani = parts and parts[0] in ("Centroid", "Bisector", "MeanOfMaximum",
                                         "LargestOfMaximum", "SmallestOfMaximum")
        fail(path, dline, f"output {var.name!r}: defuzzifier {value!r}"
                          + (" (a Mamdani system)" if mamdani else "")
                          + " is not supported (WeightedAverage or WeightedSum, TakagiSugeno)")
    defuzz = kinds[parts[0]]
    # fuzzylite 8 aggregates the degrees of the rules naming the same term: none (or
    # UnboundedSum) sums them, as the hardware does; another S-norm only matters when a term
    # is named by two rules (checked once the rules are read)
    value, line = var.props.get("aggregation", ("none", var.line))
    aggregation = None if value in ("none", "UnboundedSum") else (value, line)
    value, line = var.props.get("default", ("nan", var.line))
    default = float("nan") if value.lower() == "nan" else number(value, path, line, "default")
    middle = (lo + hi) / 2
    if not math.isnan(default) and default != middle:
        warnings.warn(f"{where(path, line)}: output {var.name!r}: fuzzylite outputs the default "
                      f"{default:g} when no rule fires; the hardware outputs the middle of the "
                      f"range, {middle:g}", SpecWarning, stacklevel=4)
    terms = {}
    for name, kind, params, tline in var.terms:
        if kind not in ("Constant", "Linear"):
            fail(path, tline, f"output {var.name!r} term {name!r}: {kind} is not a "
                              "Takagi-Sugeno output term (Constant or Linear)")
        p = _numbers(params, path, tline, f"term {name!r}")
        if kind == "Constant":
            if len(p) != 1:
                fail(path, tline, f"output {var.name!r} term {name!r}: Constant needs 1 value, "
                                  f"not {len(p)}")
            terms[name] = (0.0,) * k + p
        elif kind == "Linear":
            if len(p) not in (k, k + 1):
                fail(path, tline, f"output {var.name!r} term {name!r}: Linear needs {k} or "
                                  f"{k + 1} coefficients (one per input variable, then the "
                                  f"constant), not {len(p)}")
            terms[name] = p if len(p) == k + 1 else p + (0.0,)
    if len(terms) != len(var.terms):
        names = [t[0] for t in var.terms]
        dup = next(nm for nm in names if names.count(nm) > 1)
        fail(path, var.line, f"output {var.name!r}: term {dup!r} given twice")
    # range: p p (fuzzylite's Takagi-Sugeno evaluation does not read it)
    lo, hi = output_range(lo, hi, index, rline, degenerate)
    try:
        return (Output(port_name(var.name, path, var.line, "output"), lo, hi), terms, defuzz,
                dline, aggregation)
    except ValueError as exc:
        fail(path, var.line, str(exc))


def _rule(text, line, path, inputs, outputs, out_terms, in_names, out_names):
    """(Rule, connective used with 2+ propositions or None, [(output, term name)])."""
    if "(" in text or ")" in text:
        fail(path, line, f"rule {text!r}: parentheses are not supported (one connective per "
                         "rule)")
    words = text.split()
    if not words or words[0] != "if" or "then" not in words:
        fail(path, line, f"rule {text!r}: expected 'if ... then ...'")
    then = words.index("then")
    ant, cons = words[1:then], words[then + 1:]
    weight = 1.0
    if "with" in cons:
        w = cons.index("with")
        if w != len(cons) - 2:
            fail(path, line, f"rule {text!r}: expected 'with WEIGHT' at the end")
        weight = number(cons[-1], path, line, "rule weight")
        cons = cons[:w]
    if not 0.0 <= weight <= 1.0:
        fail(path, line, f"rule weight {weight:g} must be in [0, 1]")
    k = len(inputs)
    names = {v: i for i, v in enumerate(in_names)}
    antecedents, negated = [None] * k, [False] * k
    connectives = set()
    props = _split(ant, path, line, text, connectives)
    if len(connectives) > 1:
        fail(path, line, f"rule {text!r}: mixing 'and' and 'or' in one antecedent is not "
                         "supported")
    for prop in props:
        var, is_not, term = _proposition(prop, path, line, text)
        if var not in names:
            fail(path, line, f"rule: {var!r} is not an input variable"
                 + (" (an output in the antecedent: chained systems are not supported)"
                    if var in out_names else ""))
        i = names[var]
        if antecedents[i] is not None:
            fail(path, line, f"rule: input {var!r} appears twice in the antecedent")
        try:
            antecedents[i] = inputs[i].mf_index(term)
        except ValueError as exc:
            fail(path, line, f"rule: {exc}")
        negated[i] = is_not
    connective = connectives.pop() if connectives else "and"
    onames = {o: j for j, o in enumerate(out_names)}
    consequents = [None] * len(outputs)
    named = []
    cconn = set()
    for prop in _split(cons, path, line, text, cconn):
        var, is_not, term = _proposition(prop, path, line, text)
        if cconn - {"and"}:
            fail(path, line, f"rule {text!r}: consequents are joined by 'and' only")
        if is_not:
            fail(path, line, f"rule: 'not' in the consequent ({var} is not {term}) is not "
                             "supported")
        if var not in onames:
            fail(path, line, f"rule: {var!r} is not an output variable")
        j = onames[var]
        if consequents[j] is not None:
            fail(path, line, f"rule: output {var!r} appears twice in the consequent")
        if term not in out_terms[j]:
            fail(path, line, f"rule: output {var!r} has no term {term!r}")
        consequents[j] = out_terms[j][term]
        named.append((j, term))
    if weight == 0.0:
        warnings.warn(f"{where(path, line)}: rule of weight 0 never fires; left out",
                      SpecWarning, stacklevel=4)
        return None, None, ()
    used = connective if len(props) > 1 else None
    return Rule(tuple(antecedents), tuple(consequents), tuple(negated),
                connective if len(props) > 1 else "and", weight), used, named


def _split(words, path, line, text, connectives):
    """Propositions (lists of words) of ``words`` joined by and/or; records the joiners."""
    props, cur = [], []
    for w in words:
        if w in ("and", "or"):
            if not cur:
                fail(path, line, f"rule {text!r}: '{w}' without a proposition before it")
            connectives.add(w)
            props.append(cur)
            cur = []
        else:
            cur.append(w)
    if not cur:
        fail(path, line, f"rule {text!r}: an empty proposition")
    props.append(cur)
    return props


def _proposition(words, path, line, text):
    if len(words) < 3 or words[1] != "is":
        fail(path, line, f"rule {text!r}: expected 'VARIABLE is [not] TERM', not "
                         f"{' '.join(words)!r}")
    var, rest = words[0], words[2:]
    is_not = False
    if rest[0] == "not":
        is_not, rest = True, rest[1:]
    if len(rest) != 1:
        fail(path, line, f"rule: hedge {rest[0]!r} in '{' '.join(words)}' is not supported "
                         "(only 'not')")
    return var, is_not, rest[0]


def parse_fll(lines, *, path=None, n=None, t=None):
    """The :class:`FuzzySystem` of the lines of a ``.fll`` file (``path`` names it in errors)."""
    n, t = resolution(n, t)
    name, variables, blocks = _sections(lines, path)
    in_vars = [v for v in variables if v.kind == "InputVariable"]
    out_vars = [v for v in variables if v.kind == "OutputVariable"]
    if not in_vars:
        fail(path, None, "no InputVariable")
    if not out_vars:
        fail(path, None, "no OutputVariable")
    inputs = [_input(v, path) for v in in_vars]
    k = len(inputs)
    degenerate = {}
    outs = [_output(v, path, k, j, degenerate) for j, v in enumerate(out_vars)]
    outputs = [o[0] for o in outs]
    defuzz = {o[2] for o in outs}
    if len(defuzz) > 1:
        fail(path, outs[1][3], "outputs with different defuzzifiers (WeightedAverage and "
                               "WeightedSum) are not supported")
    rules, tnorm, tnorm_line = [], None, None
    first_use = {}
    for block in blocks:
        _check_keys(block, _BLOCK_KEYS, path)
        if not _enabled(block, path):
            continue
        value, aline = block.props.get("activation", ("General", block.line))
        if value not in ("General", "none"):
            fail(path, aline, f"rule block activation {value!r} is not supported (General: "
                              "every rule)")
        conj, cline = block.props.get("conjunction", ("none", block.line))
        disj, dline = block.props.get("disjunction", ("none", block.line))
        for text, line in block.rules:
            rule, used, named = _rule(text, line, path, inputs, outputs,
                                      [o[1] for o in outs], [v.name for v in in_vars],
                                      [v.name for v in out_vars])
            if rule is None:
                continue
            for j, term in named:
                if (j, term) in first_use and outs[j][4] is not None:
                    agg, aline = outs[j][4]
                    fail(path, aline, f"output {outputs[j].name!r}: aggregation {agg} of the "
                                      f"term {term!r}, named by the rules at lines "
                                      f"{first_use[(j, term)]} and {line}, is not supported "
                                      "(none: every rule's degree counts)")
                first_use.setdefault((j, term), line)
            if used == "and":
                if conj not in _TNORMS:
                    fail(path, cline, f"conjunction {conj!r} (used by the rule at line {line}) "
                                      "is not supported: Minimum or AlgebraicProduct")
                if tnorm is not None and tnorm != _TNORMS[conj]:
                    fail(path, cline, f"conjunction {conj!r} differs from the one at line "
                                      f"{tnorm_line} (one t-norm per system)")
                tnorm, tnorm_line = _TNORMS[conj], cline
            elif used == "or" and disj != "Maximum":
                fail(path, dline, f"disjunction {disj!r} (used by the rule at line {line}) is "
                                  "not supported: Maximum")
            rules.append(rule)
    if not rules:
        fail(path, blocks[0].line if blocks else None, "no rule (in an enabled RuleBlock)")
    for j, var in enumerate(out_vars):
        if all(r.consequents[j] is None for r in rules):
            fail(path, var.line, f"output {var.name!r} is named by no rule (it would always be "
                                 "its default)")
    return make_system(path, None, n=n, t=t, inputs=tuple(inputs), outputs=tuple(outputs),
                       rules=tuple(rules), tnorm=tnorm or "min", defuzz=defuzz.pop(),
                       name=name, degenerate=degenerate)
