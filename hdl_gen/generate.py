"""Verilog generation of the TS-FIMM, the Fuzzy-PI controllers and the binary32 units.

:func:`build` elaborates one design and converts it to Verilog with
``amaranth.back.verilog.convert(..., emit_src=False)``; the result is deterministic and holds no
path. Every file starts with a header comment giving the generator version, every parameter,
the latency and the main formats of the width plan; the meta dictionary
(:attr:`Generated.meta`, written as ``<name>.json``) holds the same in a machine-readable form.

Designs and top-level module names (``<arch>`` is ``os`` for one-shot, ``p`` for pipeline, or
the list of cuts joined by ``_`` for explicit ``stages``; ``_s<hash>`` is appended for a spec
other than the paper's controller, the first 8 hex digits of the SHA-256 of its TOML):

============  ==============================  =============================================
design        module name                     ports (besides clk, rst, in_valid, out_valid)
============  ==============================  =============================================
tsfimm        ``tsfimm_<arch>_n<N>_t<T>``     x0, x1 -> vd
fuzzypi       ``fuzzypi_<arch>_n<N>_t<T>``    ysp, y -> r
fuzzypi3      ``fuzzypi3_<arch>_n<N>_t<T>``   ysp0..2, y0..2 -> r0..2
fp2f          ``fp2f_w<W>_f<F>``              value -> result   (binary32 units: output
fdiv          ``fdiv``                        a, b -> q          registered, latency 1)
f2fp          ``f2fp_n<N>``                   f -> value
============  ==============================  =============================================
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import re
from pathlib import Path

import amaranth
from amaranth.back import verilog
from amaranth.hdl import Module, Mux
from amaranth.lib import wiring
from amaranth.lib.wiring import In, Out

from golden.formats import Q
from golden.validate import check_int
from golden.plan import make_plan
from golden.spec import N_RANGE, T_RANGE, ControllerSpec, load_spec, paper_controller

from . import __version__
from .tsfimm import ARCH_STAGES, CUTS, TSFIMM

__all__ = ["DESIGNS", "ARCHS", "ARCH_TAGS", "Generated", "RegisteredUnit", "build",
           "module_name", "paper_configs"]

#: Designs :func:`build` knows.
DESIGNS = ("tsfimm", "fuzzypi", "fuzzypi3", "fp2f", "fdiv", "f2fp")
#: Architectures of the TS-FIMM and the Fuzzy-PI tops.
ARCHS = tuple(ARCH_STAGES)
#: Short architecture tags used in module names.
ARCH_TAGS = {"oneshot": "os", "pipeline": "p"}

_CONTROLLERS = ("tsfimm", "fuzzypi", "fuzzypi3")
_UNITS = ("fp2f", "fdiv", "f2fp")


@dataclasses.dataclass(frozen=True)
class Generated:
    """One generated top.

    Attributes
    ----------
    name : str
        Verilog module name of the top (also the file stem).
    verilog : str
        The Verilog text, header included.
    meta : dict
        Generator version, parameters, latency, ports (width, direction, format), plan summary
        and register cuts; JSON-serialisable.
    """

    name: str
    verilog: str
    meta: dict

    @property
    def meta_json(self) -> str:
        """``meta`` as deterministic JSON text (sorted keys, trailing newline)."""
        return json.dumps(self.meta, indent=2, sort_keys=True) + "\n"

    def write(self, directory) -> tuple:
        """Write ``<directory>/<name>.v`` and ``<name>.json``; return the two paths."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        v_path = directory / f"{self.name}.v"
        j_path = directory / f"{self.name}.json"
        v_path.write_text(self.verilog)
        j_path.write_text(self.meta_json)
        return v_path, j_path


class RegisteredUnit(wiring.Component):
    """A combinational binary32 unit with a valid strobe and an output register (latency 1).

    ``out_valid`` and every output are loaded on each clock from ``in_valid`` and the unit's
    outputs; an output is 0 on every cycle where ``out_valid`` is 0 (as the TS-FIMM's ``vd``).
    This is the top the generator writes for ``fp2f``, ``fdiv`` and ``f2fp``, so a testbench
    samples them like the other tops.

    Parameters
    ----------
    unit : wiring.Component
        The unit, with a ``latency`` of 0 and a flat signature of ``In``/``Out`` ports.

    Attributes
    ----------
    in_valid : In(1)
    <the unit's inputs>
    out_valid : Out(1)
    <the unit's outputs>

    Notes
    -----
    Latency ``unit.latency + 1``. Cost: the unit and one register per output bit.
    """

    def __init__(self, *, unit):
        if not isinstance(unit, wiring.Component):
            raise TypeError(f"unit must be an amaranth wiring.Component, not {unit!r}")
        if unit.latency != 0:
            raise ValueError(f"unit must be combinational (latency 0), not {unit.latency}")
        self._unit = unit
        members = {"in_valid": In(1)}
        outs = {}
        for name, member in unit.signature.members.items():
            if not member.is_port or member.dimensions:
                raise ValueError(f"unit port {name!r} must be a plain port")
            if name in ("in_valid", "out_valid"):
                raise ValueError(f"unit port {name!r} clashes with the strobes")
            if member.flow == In:
                members[name] = In(member.shape)
            else:
                outs[name] = Out(member.shape)
        members["out_valid"] = Out(1)
        members.update(outs)
        self._outputs = tuple(outs)
        super().__init__(members)

    @property
    def unit(self):
        return self._unit

    @property
    def latency(self) -> int:
        """Clock cycles from the inputs to the outputs: the unit's latency + 1."""
        return self._unit.latency + 1

    def elaborate(self, platform):
        m = Module()
        m.submodules.unit = unit = self._unit
        for name, member in unit.signature.members.items():
            if member.flow == In:
                m.d.comb += getattr(unit, name).eq(getattr(self, name))
        # output register: result = in_valid ? unit(inputs) : 0
        m.d.sync += self.out_valid.eq(self.in_valid)
        for name in self._outputs:
            m.d.sync += getattr(self, name).eq(Mux(self.in_valid, getattr(unit, name), 0))
        return m


def _resolve_spec(spec, n, t) -> ControllerSpec:
    if spec is None:
        return paper_controller(n=check_int("n", n, *N_RANGE), t=check_int("t", t, *T_RANGE))
    if isinstance(spec, (str, Path)):
        return load_spec(spec, n=None if n is None else check_int("n", n, *N_RANGE),
                         t=None if t is None else check_int("t", t, *T_RANGE))
    if isinstance(spec, ControllerSpec):
        return spec.with_resolution(n=None if n is None else check_int("n", n, *N_RANGE),
                                    t=None if t is None else check_int("t", t, *T_RANGE))
    raise TypeError(f"spec must be None, a ControllerSpec or a TOML file path, not {spec!r}")


def _spec_tag(specs, references) -> str:
    """Empty when every spec is the paper's, else ``_s`` + 8 hex digits of their SHA-256."""
    if tuple(specs) == tuple(references):
        return ""
    text = "".join(spec.to_toml() for spec in specs)
    return "_s" + hashlib.sha256(text.encode()).hexdigest()[:8]


def _stages_tag(stages) -> str:
    for arch, cuts in ARCH_STAGES.items():
        if tuple(stages) == cuts:
            return ARCH_TAGS[arch]
    return "_".join(stages) if stages else "comb"


def module_name(design: str, *, arch_tag: str = "", n=None, t=None, spec_tag: str = "",
                width=None, frac_bits=None) -> str:
    """Top-level module name of a design (see the module docstring)."""
    if design in _CONTROLLERS:
        return f"{design}_{arch_tag}_n{n}_t{t}{spec_tag}"
    if design == "fp2f":
        f = f"m{-frac_bits}" if frac_bits < 0 else str(frac_bits)
        return f"fp2f_w{width}_f{f}"
    if design == "fdiv":
        return "fdiv"
    return f"f2fp_n{n}"


def _port_list(verilog_text: str, name: str) -> list:
    match = re.search(rf"^module {re.escape(name)}\(([^)]*)\);", verilog_text, re.M)
    if match is None:
        raise RuntimeError(f"generated Verilog has no module {name!r}")
    return [p.strip() for p in match.group(1).split(",") if p.strip()]


def _port_meta(name, direction, width, fmt, signed_=False) -> dict:
    return {"name": name, "direction": direction, "width": width, "signed": signed_,
            "format": fmt}


def _q_port(name, direction, q: Q) -> dict:
    return _port_meta(name, direction, q.width, q.paper_name, q.signed)


def _header(name, meta) -> str:
    p = meta["parameters"]
    lines = [f"// {name}: generated by hdl_gen {meta['version']} (tsfuzzy-hdl), "
             f"Amaranth {meta['amaranth']}",
             f"// design: {meta['design']}",
             "// parameters: " + ", ".join(f"{k}={_plain(v)}" for k, v in sorted(p.items())),
             f"// latency: {meta['latency']} clock edge(s), initiation interval 1; "
             + (meta["axis"]["clocking"] if "axis" in meta else
                "clk rising edge, rst synchronous active high"),
             "// ports: " + ", ".join(f"{q['name']} {q['direction']} {q['format']}"
                                      for q in meta["ports"])]
    if "axis" in meta:
        from .axis import header_lines
        lines += header_lines(meta["axis"])
    if meta.get("stages") is not None:
        lines.append("// register cuts: " + (", ".join(meta["stages"]) or "(none)"))
    if meta.get("plan"):
        plan = meta["plan"]
        if isinstance(plan, list):
            for j, pj in enumerate(plan):
                lines.append(f"// plan joint {j}: " + ", ".join(f"{k}={v}" for k, v in pj.items()))
        else:
            lines.append("// plan: " + ", ".join(f"{k}={v}" for k, v in plan.items()))
    return "\n".join(lines) + "\n"


def _plain(v):
    if isinstance(v, (list, tuple)):
        return "[" + " ".join(map(str, v)) + "]"
    return v


def _controller(design, arch, n, t, spec, stages, kw):
    if kw:
        raise TypeError(f"{design} takes no parameter {sorted(kw)[0]!r}")
    if arch is None:
        arch = "oneshot"
    if arch not in ARCH_STAGES:
        raise ValueError(f"arch must be one of {', '.join(ARCHS)}, not {arch!r}")
    if isinstance(stages, str):
        stages = tuple(s for s in stages.split(",") if s)
    elif stages is not None:
        stages = tuple(stages)
    if design == "fuzzypi3":
        from golden.setpoints import TORQUE_LIMITS_NM
        if isinstance(spec, (list, tuple)):
            if len(spec) != 3:
                raise ValueError(f"spec for fuzzypi3 must be one spec or three, not {len(spec)}")
            specs = tuple(_resolve_spec(s, n, t) for s in spec)
        else:
            base = _resolve_spec(spec, n, t)
            specs = tuple(base.replace(vmin=lo, vmax=hi) for lo, hi in TORQUE_LIMITS_NM)
        refs = tuple(paper_controller(n=s.n, t=s.t, vmin=lo, vmax=hi)
                     for s, (lo, hi) in zip(specs, TORQUE_LIMITS_NM))
    else:
        specs = (_resolve_spec(spec, n, t),)
        refs = (paper_controller(n=specs[0].n, t=specs[0].t),)
    plans = tuple(make_plan(s) for s in specs)
    if design == "tsfimm":
        if stages is not None and len(stages) == 0:
            raise ValueError("stages must hold at least one cut for a generated tsfimm top "
                             "(it needs a clock); allowed: " + ", ".join(CUTS))
        make = lambda st: TSFIMM(plan=plans[0].tsfim, arch=arch, stages=st)
    elif design == "fuzzypi":
        from .fuzzypi import FuzzyPI
        make = lambda st: FuzzyPI(plan=plans[0], arch=arch, stages=st)
    else:
        from .fuzzypi import FuzzyPI3
        make = lambda st: FuzzyPI3(plans=plans, arch=arch, stages=st)
    top = make(stages)
    tsf_stages = top.joints[0].stages if design == "fuzzypi3" else top.stages
    if stages is None:
        arch_tag = ARCH_TAGS[arch]
    elif design == "tsfimm":
        arch_tag = _stages_tag(stages)
    else:
        # the TS-FIMM cuts of the Fuzzy-PI variants (hdl_gen.fuzzypi): none one-shot, the
        # TS-FIMM-P cuts pipelined
        default = () if arch == "oneshot" else ARCH_STAGES[arch]
        arch_tag = ARCH_TAGS[arch] if stages == default else \
            f"{ARCH_TAGS[arch]}_{'_'.join(stages) or 'comb'}"
    spec_tag = _spec_tag(specs, refs)
    spec0 = specs[0]
    name = module_name(design, arch_tag=arch_tag, n=spec0.n, t=spec0.t, spec_tag=spec_tag)
    params = {"design": design, "arch": arch, "n": spec0.n, "t": spec0.t,
              "f0": plans[0].tsfim.f0, "f1": plans[0].tsfim.f1,
              "spec": spec_tag[2:] if spec_tag else "paper", "stages": list(tsf_stages)}
    if design == "tsfimm":
        ts = plans[0].tsfim
        ports = [_q_port("x0", "in", ts.x), _q_port("x1", "in", ts.x),
                 _q_port("vd", "out", ts.vd)]
    elif design == "fuzzypi":
        p = plans[0]
        ports = [_q_port("ysp", "in", p.ipm.y), _q_port("y", "in", p.ipm.y),
                 _q_port("r", "out", p.im.r)]
    else:
        ports = ([_q_port(f"ysp{j}", "in", p.ipm.y) for j, p in enumerate(plans)]
                 + [_q_port(f"y{j}", "in", p.ipm.y) for j, p in enumerate(plans)]
                 + [_q_port(f"r{j}", "out", p.im.r) for j, p in enumerate(plans)])
    extra = {"stages": list(tsf_stages),
             "plan": plans[0].summary() if len(plans) == 1 else [p.summary() for p in plans],
             "multipliers": sum(len(p.tsfim.rules) for p in plans),
             "spec_toml": [s.to_toml() for s in specs]}
    return top, name, params, ports, extra


def _unit(design, arch, n, t, spec, stages, kw):
    if arch not in (None, ""):
        raise ValueError(f"arch does not apply to {design} (got {arch!r}); leave it out")
    if stages is not None:
        raise ValueError(f"stages does not apply to {design}; leave it out")
    from .float32 import F2FP, FDiv, FP2F
    kw = dict(kw)
    if design == "fp2f":
        width = kw.pop("width", None)
        frac = kw.pop("frac_bits", None)
        if "frac" in kw:
            if frac is not None:
                raise TypeError("give frac or frac_bits, not both")
            frac = kw.pop("frac")
        if kw:
            raise TypeError(f"fp2f takes no parameter {sorted(kw)[0]!r}")
        if width is None or frac is None:
            if n is None or t is None or width is not None or frac is not None:
                raise ValueError("fp2f needs width and frac_bits (or n and t: then the "
                                 "numerator format of the paper's controller is used)")
            num = make_plan(_resolve_spec(spec, n, t)).tsfim.num
            width, frac = num.width, num.frac_bits
        width = check_int("width", width, 2, 128)
        frac = check_int("frac_bits", frac, width - 128, 126)
        unit = FP2F(width=width, frac_bits=frac)
        name = module_name("fp2f", width=width, frac_bits=frac)
        params = {"design": design, "width": width, "frac_bits": frac}
        ports = [_q_port("value", "in", Q(width - frac, frac, True)),
                 _port_meta("result", "out", 32, "binary32")]
    elif design == "fdiv":
        if kw:
            raise TypeError(f"fdiv takes no parameter {sorted(kw)[0]!r}")
        unit = FDiv()
        name = module_name("fdiv")
        params = {"design": design}
        ports = [_port_meta("a", "in", 32, "binary32"), _port_meta("b", "in", 32, "binary32"),
                 _port_meta("q", "out", 32, "binary32")]
    else:
        if kw:
            raise TypeError(f"f2fp takes no parameter {sorted(kw)[0]!r}")
        n = check_int("n", n, *N_RANGE)
        unit = F2FP(n=n)
        name = module_name("f2fp", n=n)
        params = {"design": design, "n": n}
        ports = [_port_meta("f", "in", 32, "binary32"),
                 _q_port("value", "out", Q(1, n, True))]
    return RegisteredUnit(unit=unit), name, params, ports, {"stages": None}


def build(design: str, arch: str | None = None, *, n: int | None = None, t: int | None = None,
          spec=None, stages=None, interface: str = "flat", **kw) -> Generated:
    """Elaborate ``design`` and convert it to Verilog.

    Parameters
    ----------
    design : str
        One of :data:`DESIGNS`.
    arch : str or None
        ``"oneshot"`` (default) or ``"pipeline"`` for tsfimm, fuzzypi, fuzzypi3; None for the
        binary32 units.
    n, t : int
        Resolutions N (4..20) and T (2..12). ``f2fp`` needs only ``n``; ``fdiv`` neither.
    spec : None, ControllerSpec or path
        The controller; None for the paper's controller (SPEC §3). ``n``/``t`` override its
        resolutions. For fuzzypi3 one spec (used for the three joints with the torque limits
        of SPEC §6) or a sequence of three.
    stages : sequence of str or None
        Explicit register cuts of the TS-FIMM (see :data:`hdl_gen.tsfimm.CUTS`).
    width, frac_bits : int
        fp2f only: input width and fractional bits (default: the numerator format of the
        plan at ``n``, ``t``).
    interface : str
        ``"flat"`` (default: clk, rst, in_valid, out_valid and the data ports) or ``"axis"``
        (tsfimm, fuzzypi, fuzzypi3: AXI4-Stream, :class:`hdl_gen.axis.AxisWrapper`; the
        module name gets ``_axis``).

    Returns
    -------
    Generated
    """
    if design not in DESIGNS:
        raise ValueError(f"design must be one of {', '.join(DESIGNS)}, not {design!r}")
    from .axis import check_interface, wrap
    interface = check_interface(design, interface)
    make = _controller if design in _CONTROLLERS else _unit
    top, name, params, ports, extra = make(design, arch, n, t, spec, stages, kw)
    if interface == "axis":
        top, name, params, all_ports, extra = wrap(top, name, params, ports, extra)
    text = verilog.convert(top, name=name, emit_src=False)
    if interface == "flat":
        clocked = "clk" in _port_list(text, name)
        all_ports = ([_port_meta("clk", "in", 1, "clock"), _port_meta("rst", "in", 1, "reset")]
                     if clocked else [])
        all_ports += [_port_meta("in_valid", "in", 1, "bit")]
        all_ports += [p for p in ports if p["direction"] == "in"]
        all_ports += [_port_meta("out_valid", "out", 1, "bit")]
        all_ports += [p for p in ports if p["direction"] == "out"]
    expected = sorted(p["name"] for p in all_ports)
    found = sorted(_port_list(text, name))
    if expected != found:
        raise RuntimeError(f"generated ports {found} differ from the expected {expected}")
    meta = {"generator": "hdl_gen", "version": __version__, "amaranth": amaranth.__version__,
            "name": name, "design": design, "parameters": params, "latency": top.latency,
            "initiation_interval": 1, "ports": all_ports}
    meta.update(extra)
    return Generated(name=name, verilog=_header(name, meta) + _clean_banner(text), meta=meta)


def _clean_banner(text: str) -> str:
    """Drop the build-machine details (a compiler path) from Yosys's banner comment."""
    return re.sub(r"^/\* Generated by Yosys (\S+) \(.*\) \*/$",
                  r"/* Generated by Yosys \1 (Amaranth builtin) */", text, count=1, flags=re.M)


def paper_configs(include_fuzzypi: bool = True) -> list:
    """The configurations written to ``rtl_out/``: ``[(design, arch, n, t), ...]``.

    TS-FIMM both variants at (N, T) = (8, 4) and (16, 10); Fuzzy-PI both variants at
    N = 8 and 16, T = 10 (unless ``include_fuzzypi`` is false).
    """
    configs = [("tsfimm", arch, n, t) for n, t in ((8, 4), (16, 10)) for arch in ARCHS]
    if include_fuzzypi:
        configs += [("fuzzypi", arch, n, 10) for n in (8, 16) for arch in ARCHS]
    return configs
