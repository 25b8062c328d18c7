"""The formats of a retunable core (``--tunable consequents``, docs/tunable.md).

A core generated with ``--tunable consequents`` holds every rule's consequent coefficients
(Aq per input and Cq, for every output the rule drives) and its weight W in registers that
the host rewrites over AXI4-Lite (``hdl_gen.regbank``). Its formats cannot be those of the
constants of the spec it was generated from: they are the widest its structure allows, so that
any value the fields can take is computed exactly:

- coefficients: cf = N + :data:`golden.plan.COEF_GUARD_BITS` fractional bits (the most the
  plan ever gives), signed fields holding [-2^E, 2^E) output units per input unit, E the
  smallest integer >= 1 with every coefficient and constant of the generating spec in
  [-2^(E-1), 2^(E-1)] (at least twice the generating spec's largest magnitude);
- weights: Mw = N + :data:`golden.plan.MU_GUARD_BITS` fractional bits for every rule (also
  those of weight 1), unsigned fields of Mw + 1 bits (W up to 2^(Mw+1) - 1);
- Z at zf = min(N + cf, N + Z_GUARD_BITS) fractional bits (no trailing zeros assumed), and
  O, O·Z, NUM, DEN sized for every value of the fields;
- the ports' scales (inputs and outputs) are the generating spec's: a controller B loaded into
  the core is computed in them (an output that B drives beyond the core's output range
  saturates, as any value beyond it does).

The membership functions, the rules' antecedents and connectives, N, T, the t-norm and the
defuzzification are the structure, fixed in the core: :func:`structure` states it,
:func:`structure_violation` names the first difference of a controller B.
"""

from __future__ import annotations

import dataclasses
from fractions import Fraction

from ..plan import COEF_GUARD_BITS, MU_GUARD_BITS
from .scaling import Scale, output_scales

__all__ = ["TUNABLE", "BUILT", "SIDE_POINTS", "mf_used", "mf_field", "TunableFormats", "tunable_formats", "tunable_plan", "structure",
           "structure_violation", "field_names", "core_formats", "core_plan", "PI_FIELDS",
           "PIFormats", "PI_MAX_SETS", "pi_formats", "pi_core_im", "pi_values",
           "pi_controller"]

#: The values of ``--tunable``.
TUNABLE = ("none", "consequents", "all")
#: The values built so far.
BUILT = ("none", "consequents", "all")

#: The breakpoints of each side of a piecewise MF: ``(lo point, hi point)`` per side, in the
#: order of ``golden.general.plan._sides``.
SIDE_POINTS = {"rt": ((0, 1),), "lt": ((0, 1),), "tri": ((0, 1), (1, 2)),
               "trap": ((0, 1), (2, 3))}


@dataclasses.dataclass(frozen=True)
class TunableFormats:
    """The fields' formats of a retunable core (see the module docstring)."""

    kind: str            #: "consequents"
    n: int
    t: int
    cf: int              #: fractional bits of every coefficient field
    coef_int: int        #: E: a coefficient field holds [-2^E, 2^E) output units
    w_bits: int          #: Mw: fractional bits of every weight field
    out_scales: tuple    #: the core's output scales (golden.general.scaling.Scale)
    #: ``all``: M, the fractional bits of every degree (N + MU_GUARD_BITS: any breakpoint)
    m: int | None = None
    #: ``all``: G, the right shift after every ramp's slope product (the largest g any pair
    #: of breakpoints of the format [s(2T+1).T] needs: then rhu(delta·k, G) is the exact ramp)
    g: int | None = None

    @property
    def f(self) -> int:
        return max(self.n, self.t)

    @property
    def point_width(self) -> int:
        """Bits of a breakpoint field (signed, units 2^-T: [s(2T+1).T])."""
        return 2 * self.t + 1

    @property
    def point_range(self) -> tuple:
        top = 1 << (2 * self.t)
        return -top, top - 1

    @property
    def k_max(self) -> int:
        """The largest slope k = ceil(2^(M+T-F+G) / w) (w = 1)."""
        return 1 << (self.m + self.t - self.f + self.g)

    @property
    def k_width(self) -> int:
        """Bits of a slope field (unsigned)."""
        return self.k_max.bit_length()

    @property
    def sample_width(self) -> int:
        """Bits of a smooth MF's sample field (unsigned, [u(M+1).M], values in [0, 2^M])."""
        return self.m + 1

    @property
    def coef_width(self) -> int:
        """Bits of a coefficient field (signed)."""
        return 1 + self.coef_int + self.cf

    @property
    def coef_range(self) -> tuple:
        """(lowest, highest) integer of a coefficient field, units 2^-cf."""
        top = 1 << (self.coef_int + self.cf)
        return -top, top - 1

    @property
    def weight_width(self) -> int:
        """Bits of a weight field (unsigned)."""
        return self.w_bits + 1

    @property
    def w_max(self) -> int:
        """Largest integer a weight field holds (units 2^-Mw)."""
        return (1 << self.weight_width) - 1

    def zfull_range(self, n: int, k: int) -> tuple:
        """Range of sum_i Aq_i R_i + Cq 2^N over every field value and raw input (k inputs)."""
        lo, hi = self.coef_range
        xlo, xhi = -(1 << n), (1 << n) - 1
        corners = (lo * xlo, lo * xhi, hi * xlo, hi * xhi)
        return (lo << n) + k * min(corners), (hi << n) + k * max(corners)

    def to_dict(self) -> dict:
        """JSON-able form (the sidecar's ``tunable.formats``)."""
        return {"kind": self.kind, "n": self.n, "t": self.t, "cf": self.cf,
                "coef_int": self.coef_int, "coef_bits": self.coef_width,
                "w_bits": self.w_bits, "weight_bits": self.weight_width,
                "out_scales": [[s.center, s.scale] for s in self.out_scales]} | (
                    {} if self.m is None else {"m": self.m, "g": self.g,
                                               "point_bits": self.point_width,
                                               "k_bits": self.k_width})

    @classmethod
    def from_dict(cls, d: dict) -> "TunableFormats":
        """The formats written by :meth:`to_dict`."""
        try:
            return cls(kind=str(d["kind"]), n=int(d["n"]), t=int(d["t"]), cf=int(d["cf"]),
                       coef_int=int(d["coef_int"]), w_bits=int(d["w_bits"]),
                       out_scales=tuple(Scale(float(c), float(s)) for c, s in d["out_scales"]),
                       m=None if d.get("m") is None else int(d["m"]),
                       g=None if d.get("g") is None else int(d["g"]))
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"tunable.formats: not the generator's formats ({exc})") from None


def _log2_ceil(v: Fraction) -> int:
    e = 0
    while Fraction(1 << e) < v:
        e += 1
    while e > 0 and Fraction(1 << (e - 1)) >= v:
        e -= 1
    return e


def tunable_formats(system, kind: str = "consequents") -> TunableFormats:
    """The formats of a core generated from ``system`` with ``--tunable kind``."""
    from .plan import make_general_plan

    if kind not in BUILT[1:]:
        raise ValueError(f"tunable must be one of {', '.join(BUILT[1:])} for these formats, "
                         f"not {kind!r}")
    n = system.n
    m = g = None
    if kind == "all":
        # smooth MFs too: their tables' samples are fields (the kinds and each table's b stay)
        t, f = system.t, max(n, system.t)
        m = n + MU_GUARD_BITS
        # the widest ramp: w = hi - lo < 2^(2T+1) (golden.plan._ramp's g for bitlen(w) = 2T+1)
        g = f - t + 2 * (2 * t + 1) + 1
    base = make_general_plan(system)
    big = Fraction(0)
    for op in base.outputs:
        for tm in op.terms:
            for v in tm.a + (tm.c,):
                big = max(big, abs(v))
    # E >= 1 with every value in [-2^(E-1), 2^(E-1)]
    e = max(1, _log2_ceil(big) + 1) if big else 1
    return TunableFormats(kind=kind, n=n, t=system.t, cf=n + COEF_GUARD_BITS, coef_int=e,
                          w_bits=n + MU_GUARD_BITS, out_scales=tuple(output_scales(system)),
                          m=m, g=g)


def tunable_plan(system, formats: TunableFormats):
    """The plan of ``system`` in the formats of a retunable core (``system`` at the core's N
    and T: a different one is a ValueError)."""
    from .plan import make_general_plan

    if (system.n, system.t) != (formats.n, formats.t):
        raise ValueError(f"the core is N = {formats.n}, T = {formats.t}; this system is "
                         f"N = {system.n}, T = {system.t}")
    if len(system.outputs) != len(formats.out_scales):
        raise ValueError(f"the core has {len(formats.out_scales)} output(s); this system has "
                         f"{len(system.outputs)}")
    return make_general_plan(system, tunable=formats)


def structure(plan) -> dict:
    """What a retunable core of ``plan`` (``--tunable consequents``) keeps fixed, JSON-able:
    N, T, t-norm, defuzzification, per input its scale and its MFs (kind and integer
    breakpoints, or the smooth kind's parameters), per rule its antecedents, negations and
    operation, per output the rules that drive it."""
    inputs = []
    for ip, inp in zip(plan.inputs, plan.system.inputs):
        mfs = []
        for mf, smf in zip(ip.mfs, inp.mfs):
            if mf.table is not None and plan.tunable is not None and plan.tunable.kind == "all":
                # the samples are fields; the kind and the table's size 2^b + 1 stay
                mfs.append([mf.kind, ["table", mf.table.b]])
            elif mf.table is not None:
                mfs.append([mf.kind, [float(p) for p in smf.params]])
            elif plan.tunable is not None and plan.tunable.kind == "all":
                # the breakpoints are fields; the kind and its vertical edges stay
                mfs.append([mf.kind, ["step" if s.lo == s.hi else "ramp" for s in mf.sides]])
            else:
                mfs.append([mf.kind, list(mf.points)])
        inputs.append({"center": ip.scale.center, "scale": ip.scale.scale, "mfs": mfs})
    return {"n": plan.n, "t": plan.t, "tnorm": plan.tnorm, "defuzz": plan.defuzz,
            "inputs": inputs,
            "rules": [[[list(a) for a in r.antecedents], r.op] for r in plan.rules],
            "outputs": [list(op.rules) for op in plan.outputs]}


def structure_violation(core: dict, plan) -> str | None:
    """The first difference (one line) between the structure ``core`` of a retunable core
    (:func:`structure`) and that of ``plan``, or None when they agree."""
    mine = structure(plan)
    for key, what in (("n", "N"), ("t", "T"), ("tnorm", "t-norm"), ("defuzz", "defuzz")):
        if core[key] != mine[key]:
            return f"{what} is {mine[key]}; the core's is {core[key]}"
    if len(core["inputs"]) != len(mine["inputs"]):
        return (f"it has {len(mine['inputs'])} input(s); the core has "
                f"{len(core['inputs'])}")
    for i, (a, b) in enumerate(zip(core["inputs"], mine["inputs"])):
        if (a["center"], a["scale"]) != (b["center"], b["scale"]):
            return (f"input {i}: its port scale (center {b['center']:g}, scale "
                    f"{b['scale']:g}) differs from the core's (center {a['center']:g}, scale "
                    f"{a['scale']:g}): give it the core's range")
        if len(a["mfs"]) != len(b["mfs"]):
            return f"input {i} has {len(b['mfs'])} MF(s); the core's has {len(a['mfs'])}"
        for j, (ma, mb) in enumerate(zip(a["mfs"], b["mfs"])):
            if list(ma) != list(mb):
                if (ma[1] and ma[1][0] == "table") or (mb[1] and mb[1][0] == "table"):
                    what = (f"a {mb[0]} of b = {mb[1][1]} (a table of 2^b + 1 samples)"
                            if mb[1] and mb[1][0] == "table" else f"a {mb[0]}")
                    core = (f"a {ma[0]} of b = {ma[1][1]}" if ma[1] and ma[1][0] == "table"
                            else f"a {ma[0]}")
                    return (f"input {i}, MF {j}: {what} differs from the core's {core} "
                            f"(--tunable all keeps the smooth MFs' kinds and table sizes b)")
                if mb[1] and isinstance(mb[1][0], str):
                    return (f"input {i}, MF {j}: a {mb[0]} with sides {mb[1]} (ramp or "
                            f"vertical step) differs from the core's {ma[0]} with {ma[1]} "
                            f"(--tunable all keeps the MF kinds and their vertical edges)")
                return (f"input {i}, MF {j}: {mb[0]} {mb[1]} differs from the core's "
                        f"{ma[0]} {ma[1]} (--tunable consequents keeps the MFs)")
    if len(core["rules"]) != len(mine["rules"]):
        return f"it has {len(mine['rules'])} rule(s); the core has {len(core['rules'])}"
    for r, (a, b) in enumerate(zip(core["rules"], mine["rules"])):
        if [list(map(list, a[0])), a[1]] != [list(map(list, b[0])), b[1]]:
            return f"rule {r + 1}: its antecedents or connective differ from the core's"
    if len(core["outputs"]) != len(mine["outputs"]):
        return (f"it has {len(mine['outputs'])} output(s); the core has "
                f"{len(core['outputs'])}")
    for o, (a, b) in enumerate(zip(core["outputs"], mine["outputs"])):
        if list(a) != list(b):
            return f"output {o}: driven by rules {b}, the core's by rules {a}"
    return None


def field_names(plan) -> list:
    """``[(name, kind, rule, output, input), ...]`` of the fields of a retunable core, in map
    order: per rule its weight ``r<r>_w``, then per output it drives its coefficients
    ``r<r>_a<i>`` and constant ``r<r>_c`` (``r<r>_o<o>_a<i>``, ``r<r>_o<o>_c`` with several
    outputs); ``kind`` ``w``, ``a`` or ``c``. With ``--tunable all`` the MFs' fields come
    first, per MF some rule reads in input then MF order: a piecewise MF's points ``p`` and
    slopes ``k``, a smooth MF's samples ``s``."""
    several = len(plan.outputs) > 1
    out = []
    if plan.tunable is not None and plan.tunable.kind == "all":
        # per MF some rule reads: its breakpoints i<i>_m<j>_p<q>, then per ramp side its
        # slope i<i>_m<j>_k_rise / _k_fall (kind "p" / "k"; ``input`` holds (i, j, q) or
        # (i, j, side))
        for i, j in mf_used(plan):
            mf = plan.inputs[i].mfs[j]
            if mf.table is not None:
                # a smooth MF: its table's samples S_q i<i>_m<j>_s<q>, q = 0 .. 2^b (kind "s",
                # ``input`` (i, j, q))
                out += [(f"i{i}_m{j}_s{q}", "s", None, None, (i, j, q))
                        for q in range(mf.table.size)]
                continue
            out += [(f"i{i}_m{j}_p{q}", "p", None, None, (i, j, q))
                    for q in range(len(mf.points))]
            out += [(f"i{i}_m{j}_k_{s.direction}", "k", None, None, (i, j, e))
                    for e, s in enumerate(mf.sides) if s.lo != s.hi]
    drives = {}
    for o, op in enumerate(plan.outputs):
        for r in op.rules:
            drives.setdefault(r, []).append(o)
    for r in range(len(plan.rules)):
        out.append((f"r{r}_w", "w", r, None, None))
        for o in drives.get(r, ()):
            pre = f"r{r}_o{o}" if several else f"r{r}"
            out += [(f"{pre}_a{i}", "a", r, o, i) for i in range(plan.k)]
            out.append((f"{pre}_c", "c", r, o, None))
    return out


def mf_used(plan) -> list:
    """``[(input, mf), ...]``, increasing: the MFs some rule reads."""
    return sorted({(i, j) for r in plan.rules for i, j, _ in r.antecedents})


def mf_field(plan, i, j, side) -> tuple:
    """``(lo, hi, k)`` field names of side ``side`` (its index in ``mf.sides``) of MF j of
    input i in a ``--tunable all`` core (``k`` None for a vertical edge)."""
    mf = plan.inputs[i].mfs[j]
    lo, hi = SIDE_POINTS[mf.kind][side]
    sp = mf.sides[side]
    return (f"i{i}_m{j}_p{lo}", f"i{i}_m{j}_p{hi}",
            None if sp.lo == sp.hi else f"i{i}_m{j}_k_{sp.direction}")


def core_formats(meta: dict, where: str = "DESIGN.json") -> TunableFormats:
    """The formats of the retunable core whose JSON sidecar is ``meta`` (ValueError, one line,
    for a sidecar without a ``tunable`` entry)."""
    tun = meta.get("tunable") if isinstance(meta, dict) else None
    if not isinstance(tun, dict) or "formats" not in tun or "structure" not in tun:
        raise ValueError(f"{where}: not a retunable core's JSON sidecar (no 'tunable' entry; "
                         f"generate it with --tunable consequents or all)")
    try:
        return TunableFormats.from_dict(tun["formats"])
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from None


def core_plan(meta: dict, system, where: str = "DESIGN.json"):
    """The plan of controller ``system`` (at the core's N and T) in the formats of the
    retunable core ``meta``: what that core computes once loaded with it. A controller of
    another structure, or a value its fields cannot hold, is a one-line ValueError."""
    fm = core_formats(meta, where)
    try:
        plan = tunable_plan(system, fm)
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from None
    why = structure_violation(meta["tunable"]["structure"], plan)
    if why:
        raise ValueError(f"{where}: this controller's structure differs from the core's: {why}")
    if meta["tunable"].get("rule_set") == "active" and fm.m is not None:
        # --tunable all --rules active: the loaded breakpoints must keep the precondition
        from .active import active_violation

        why = active_violation(plan)
        if why:
            raise ValueError(f"{where}: this controller breaks the active-rule core's "
                             f"precondition: {why}")
    return plan


# -- the Fuzzy-PI's own constants as fields (``--tunable all``, one-channel ``fuzzypi``) -------

#: The Fuzzy-PI's fields, in map order after the TS-FIM's (``pi_<name>``).
PI_FIELDS = ("kp", "ki", "vmin", "vmax")


@dataclasses.dataclass(frozen=True)
class PIFormats:
    """The formats of a retunable Fuzzy-PI's own fields (docs/tunable.md, "The Fuzzy-PI's
    constants"):

    - ``pi_kp``, ``pi_ki``: unsigned, units 2^-N (kp_q, ki_q of docs/numerics.md §IPM), of
      ``gain_bits`` = N + E bits, E >= 1 the smallest with both gains of the generating spec
      <= 2^(E-1) (the fields hold at least twice the larger); the IPM multiplies by them and
      shifts right by ``shifts`` = (N + e0, N + e1) (a negative shift is a left shift of the
      product: the TS-FIM inputs' scale exponents e0, e1);
    - ``pi_vmin``, ``pi_vmax``: signed, in the IM's r format [s(r_bits).r_frac].

    ``y_bits`` is M, the width of ``ysp`` and ``y`` (ymax sets it: the structure, not a
    field).

    A channel core (``--channels C``, ``fuzzypi3``): ``sets`` field sets, one shared
    (``pi_kp``, ``pi_ki``) or one per channel (``pi_c<c>_kp``, ``pi_c<c>_ki``, when the spec
    gives ``[[fuzzypi.channels]]`` entries), and no limit fields (``limits`` None: its deep IM
    keeps R_prev relative to the limits); ``fixed_limits`` then holds each channel's
    (vmin_q, vmax_q), which a loaded controller must keep.
    """

    n: int
    gain_bits: int
    shifts: tuple
    r_bits: int
    r_frac: int
    y_bits: int
    sets: int = 1
    fixed_limits: tuple | None = None

    @property
    def limits(self) -> bool:
        """Whether vmin, vmax are fields."""
        return self.fixed_limits is None

    def names(self, c: int) -> tuple:
        """``(kp field, ki field)`` of channel ``c``."""
        pre = "pi" if self.sets == 1 else f"pi_c{c}"
        return f"{pre}_kp", f"{pre}_ki"

    @property
    def gain_max(self) -> int:
        return (1 << self.gain_bits) - 1

    @property
    def r_range(self) -> tuple:
        top = 1 << (self.r_bits - 1)
        return -top, top - 1

    def widths(self) -> dict:
        """``{field: (bits, signed)}``, in map order."""
        out = {}
        for c in range(self.sets):
            out.update({name: (self.gain_bits, False) for name in self.names(c)})
        if self.limits:
            out.update({"pi_vmin": (self.r_bits, True), "pi_vmax": (self.r_bits, True)})
        return out

    def to_dict(self) -> dict:
        return {"n": self.n, "gain_bits": self.gain_bits, "shifts": list(self.shifts),
                "r_bits": self.r_bits, "r_frac": self.r_frac, "y_bits": self.y_bits} | (
                    {} if self.sets == 1 and self.limits else
                    {"sets": self.sets, "fixed_limits": None if self.limits
                     else [list(v) for v in self.fixed_limits]})

    @classmethod
    def from_dict(cls, d: dict) -> "PIFormats":
        try:
            fixed = d.get("fixed_limits")
            return cls(n=int(d["n"]), gain_bits=int(d["gain_bits"]),
                       shifts=tuple(int(v) for v in d["shifts"]), r_bits=int(d["r_bits"]),
                       r_frac=int(d["r_frac"]), y_bits=int(d["y_bits"]),
                       sets=int(d.get("sets", 1)),
                       fixed_limits=None if fixed is None
                       else tuple((int(a), int(b)) for a, b in fixed))
        except (KeyError, TypeError, ValueError) as exc:
            raise ValueError(f"tunable.pi: not the generator's formats ({exc})") from None


#: Most channels of a core with one gain field set per channel.
PI_MAX_SETS = 16


def pi_formats(cplan, channel_im=None) -> PIFormats:
    """The :class:`PIFormats` of a retunable core generated from the Fuzzy-PI ``cplan``
    (:class:`golden.plan.GeneralControllerPlan`), or from the plans of a channel core's
    channels (a sequence, channel 0 first, with ``channel_im`` its
    :class:`golden.plan.ChannelIMPlan`): one gain set per channel when their
    ``[fuzzypi]`` has ``[[fuzzypi.channels]]`` entries (at most :data:`PI_MAX_SETS`; more is
    a one-line ValueError), else one shared; no limit fields."""
    plans = (cplan,) if not isinstance(cplan, (tuple, list)) else tuple(cplan)
    first = plans[0]
    n = first.n
    big = max(max(Fraction(p.ipm.kp_q, 1 << n), Fraction(p.ipm.ki_q, 1 << n)) for p in plans)
    e = max(1, _log2_ceil(big) + 1) if big else 1
    exps = tuple(ip.scale.exponent for ip in first.tsfim.inputs)
    im = first.im if channel_im is None else channel_im.im
    sets, fixed = 1, None
    if len(plans) > 1:
        from .spec_toml import pi_channels

        if pi_channels(first.system.fuzzypi) is not None:
            sets = len(plans)
            if sets > PI_MAX_SETS:
                raise ValueError(f"--tunable all with [[fuzzypi.channels]] entries: one kp, ki "
                                 f"field pair per channel, at most {PI_MAX_SETS} channels, "
                                 f"not {sets} (give the channels one set: no entries)")
        fixed = tuple(zip(channel_im.vmin_q, channel_im.vmax_q))
    return PIFormats(n=n, gain_bits=n + e, shifts=tuple(n + x for x in exps),
                     r_bits=im.r.width, r_frac=im.r.frac_bits, y_bits=first.ipm.y.width,
                     sets=sets, fixed_limits=fixed)


def pi_core_im(im):
    """The IM plan of a core whose limits are fields: ``im`` with V sized for U + any R of
    r's format (the limits, and so R, may be anywhere in r)."""
    from ..plan import Q

    u = im.u
    v = Q.for_range(u.min_int + im.r.min_int, u.max_int + im.r.max_int, im.r.frac_bits,
                    signed=True)
    return dataclasses.replace(im, v=v)


def pi_values(pf: PIFormats, system) -> dict:
    """``{field: value}``: the PI fields (:meth:`PIFormats.widths`) that load the ``[fuzzypi]``
    constants of ``system`` (controller B) into a core of the formats ``pf``, quantised as the
    plan quantises them (:func:`golden.plan.ipm_plan`, :func:`golden.plan.im_plan`); a channel
    core's per-channel gains from B's ``[[fuzzypi.channels]]`` entries. A value the fields
    cannot hold, vmin > vmax, a ymax wider than the core's ports, entries that do not match
    the core's field sets, or (a channel core) limits other than the core's is a one-line
    ValueError."""
    from ..plan import Q, ipm_plan, quantise_coefficient
    from .spec_toml import pi_channels

    pi = getattr(system, "fuzzypi", None)
    if not pi:
        raise ValueError("this controller has no [fuzzypi] table (kp, ki, ymax, vmin, vmax): "
                         "a Fuzzy-PI core's fields need one")
    n = pf.n
    per = pi_channels(pi)
    if pf.sets > 1:
        if per is None or len(per) != pf.sets:
            raise ValueError(f"the core has a kp, ki field pair per channel ({pf.sets}): give "
                             f"this controller {pf.sets} [[fuzzypi.channels]] entries")
        tables = per
    else:
        if per is not None:
            raise ValueError("the core has one kp, ki for all channels: give this controller "
                             "no [[fuzzypi.channels]] entries")
        tables = (pi,)
    m = max(ipm_plan(n=n, kp=0.0, ki=0.0, ymax=t["ymax"]).y.width for t in tables)
    if m > pf.y_bits:
        ymax = max(t["ymax"] for t in tables)
        raise ValueError(f"ymax {ymax:g} needs y ports of {m} bits; the core's are "
                         f"{pf.y_bits} (ymax sets the ports' width, part of the structure)")
    out = {}
    for c, t in enumerate(tables):
        for key, name in zip(("kp", "ki"), pf.names(c)):
            q = quantise_coefficient(t[key], n, Q(40, n, False))
            if not 0 <= q <= pf.gain_max:
                raise ValueError(f"{key} = {t[key]:g}: the core's {name} field holds "
                                 f"0 .. {pf.gain_max / (1 << n):.12g} ({pf.gain_bits} bits "
                                 f"at 2^-{n})")
            out[name] = q
    limits = [tuple(quantise_coefficient(t[key], pf.r_frac, Q(40, pf.r_frac, True))
                    for key in ("vmin", "vmax")) for t in tables]
    if not pf.limits:
        # a channel core keeps its limits: B must have the core's
        mine = limits * len(pf.fixed_limits) if len(limits) == 1 else limits
        if list(map(tuple, mine)) != list(pf.fixed_limits):
            raise ValueError("vmin, vmax: a channel core's limits are not fields (its deep IM "
                             "keeps R_prev relative to them); give this controller the core's "
                             "limits")
        return out
    lo, hi = pf.r_range
    for key, q in zip(("vmin", "vmax"), limits[0]):
        if not lo <= q <= hi:
            raise ValueError(f"{key} = {pi[key]:g}: the core's pi_{key} field holds "
                             f"[{lo / (1 << pf.r_frac):.12g}, {hi / (1 << pf.r_frac):.12g}] "
                             f"({pf.r_bits} bits at 2^-{pf.r_frac})")
        out[f"pi_{key}"] = q
    if out["pi_vmin"] > out["pi_vmax"]:
        raise ValueError(f"vmin {pi['vmin']:g} > vmax {pi['vmax']:g}")
    return out


def pi_controller(core, values: dict, pf: PIFormats | None = None, channel: int = 0):
    """The Fuzzy-PI plan ``core`` (:class:`golden.plan.GeneralControllerPlan` in the core's
    formats) with the PI fields ``values`` (:func:`pi_values`; ``pf`` the core's formats and
    ``channel`` the channel of a core with one gain set per channel): what the core computes
    once loaded with them (the golden model reads kp_q, ki_q through the gains and vmin_q,
    vmax_q; a channel core's limits stay ``core``'s)."""
    from ..plan import Q, SatConstProduct, gain_constant

    ipm = core.ipm
    n = core.n
    names = dict(zip(("kp", "ki"), pf.names(channel) if pf else ("pi_kp", "pi_ki")))
    gains = {}
    for key, old in (("kp", ipm.x0_gain), ("ki", ipm.x1_gain)):
        q = values[names[key]]
        shift = n + _exponent(core, 0 if key == "kp" else 1)
        k, s = gain_constant(q, shift)
        gains[key] = (q, SatConstProduct(k=k, shift=s, v_min=old.v_min, v_max=old.v_max,
                                         lo=old.lo, hi=old.hi))
    ipm = dataclasses.replace(ipm, kp_q=gains["kp"][0], ki_q=gains["ki"][0],
                              kp=Q.for_range(0, gains["kp"][0], n, signed=False),
                              ki=Q.for_range(0, gains["ki"][0], n, signed=False),
                              x0_gain=gains["kp"][1], x1_gain=gains["ki"][1])
    if "pi_vmin" not in values:
        return dataclasses.replace(core, ipm=ipm)
    im = dataclasses.replace(core.im, vmin_q=values["pi_vmin"], vmax_q=values["pi_vmax"])
    return dataclasses.replace(core, ipm=ipm, im=im)


def _exponent(cplan, i) -> int:
    return cplan.tsfim.inputs[i].scale.exponent
