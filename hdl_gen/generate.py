"""Verilog generation of the TS-FIMM, the Fuzzy-PI controllers and the binary32 units.

:func:`build` elaborates one design and converts it to Verilog with
``amaranth.back.verilog.convert(..., emit_src=False)``; the result is deterministic and holds no
path. Every file starts with a header comment giving the generator version, every parameter,
the latency and the main formats of the width plan; the meta dictionary
(:attr:`Generated.meta`, written as ``<name>.json``) holds the same in a machine-readable form.

The designs are the entries of :data:`REGISTRY` (one :class:`Design` each: the options it takes,
how it is elaborated, its default module name and its ports). The ports written to the meta are
read from the top component's signature, their formats from the width plan.

Default top-level module names (``--name NAME`` replaces it; the file is then ``NAME.v``).
``<arch>`` is ``os`` for one-shot, ``p`` for pipeline, or the list of cuts joined by ``_`` for
explicit ``stages``; ``_s<hash>`` is appended for a spec other than the paper's controller: the
first 8 hex digits of the SHA-256 of its TOML, so it changes with every retuned constant --
give ``name`` for a stable one; ``_active`` ends the name of a controller built with
``rules="active"`` (:class:`hdl_gen.general_active.ActiveGeneralTSFIM`):

============  ==================================  =============================================
design        default module name                 ports (besides clk, rst, in_valid, out_valid)
============  ==================================  =============================================
tsfimm        ``tsfimm_<arch>_n<N>_t<T>[_s<h>]``    x0..x{k-1} -> vd (one output) or vd_<name>
fuzzypi       ``fuzzypi_<arch>_n<N>_t<T>[_s<h>]``   ysp, y -> r
fuzzypi3      ``fuzzypi3_<arch>_c3_n<N>_t<T>[_s<h>]``  in_ch, ysp, y -> out_ch, r (+ in_ready)
fp2f          ``fp2f_w<W>_f<F>``                  value -> result   (binary32 units: output
fdiv          ``fdiv``                            a, b -> q          registered, latency 1)
f2fp          ``f2fp_n<N>``                       f -> value
============  ==================================  =============================================

Every controller is one system model (:class:`golden.general.system.FuzzySystem`): the paper's
controller and a v1 file through :func:`golden.spec.load_spec`, a v2 file
(``version = 2``), an imported ``.fis``/``.fll``; one machine builds it
(:class:`hdl_gen.general.GeneralTSFIM`). ``<h>`` hashes the file's canonical TOML (v1: the v1
text, v2: ``golden.general.spec_toml.to_toml``); ``<arch>`` is ``os``, ``p`` or the cuts
(:func:`hdl_gen.general.general_presets`; ``p<MHz><target>`` placed for a clock). The divider
of a ``wtaver`` system is the file's default -- ``binary32`` (the paper's FP2F → FDiv → F2FP)
for the paper's controller and a v1 file, ``fixed`` for a v2 or imported one -- and the other
one adds ``_fx`` or ``_b32`` after ``<arch>``. ``--interface axis`` wraps any core
(``s_axis_tdata``: x0 .. x{k-1}, x0 lowest; ``m_axis_tdata``: the outputs, the first lowest).
``--fmax``/``--target`` place its cuts from its own statement
(:func:`hdl_gen.general_timing.general_segments`; ``meta["placement"]``).
``--design fuzzypi``/``fuzzypi3`` on a system with two inputs, one output and the Fuzzy-PI gains
build :class:`hdl_gen.fuzzypi.FuzzyPI` (:func:`golden.general.plan.make_system_plan`;
``meta["system"]`` the TS-FIM's port scaling; docs/fuzzypi.md). ``--rules active`` builds :class:`hdl_gen.general_active.ActiveGeneralTSFIM` (name
ending ``_active``) where :func:`golden.general.active.active_violation` holds, else a one-line
error stating why. ``meta["general"]`` (:func:`hdl_gen.general_meta.general_meta`)
holds the port scaling: per input and output port its centre, scale, declared range and what
to feed or read, with N, T, M, cf, the latency, the multipliers and the MF kinds (and table
sizes).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import re
from pathlib import Path

import amaranth
from amaranth.back import verilog
from amaranth.hdl import Shape
from amaranth.lib import wiring

from golden.formats import Q
from golden.validate import check_int
from golden.general.convert import load_controller
from golden.general.spec_toml import to_toml
from golden.general.system import FuzzySystem
from golden.setpoints import TORQUE_LIMITS_NM, joint_specs
from golden.spec import N_RANGE, PI_KEYS, T_RANGE, V1Controller, paper_v1

from . import __version__
from .quotient import DIVIDERS
from .registered import RegisteredUnit
from .variants import ARCHS as _ARCHS

__all__ = ["Design", "Elaborated", "REGISTRY", "DESIGNS", "ARCHS", "ARCH_TAGS", "Generated",
           "RegisteredUnit", "build", "check_name", "module_name", "paper_configs",
           "place_controller"]

#: Architectures of the TS-FIMM and the Fuzzy-PI tops.
ARCHS = _ARCHS
#: Short architecture tags used in module names.
ARCH_TAGS = {"oneshot": "os", "pipeline": "p"}

#: Every build option a design may take (besides ``design`` and ``name``).
_BUILD_OPTIONS = ("arch", "n", "t", "spec", "stages", "rules", "divider", "fmax", "target",
                  "width", "frac_bits", "channels", "tunable")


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
        """Write ``<directory>/<name>.v`` and ``<name>.json``, and beside them the simulation
        model of each primitive the Verilog instantiates (``meta["sim_models"]``, e.g.
        ``MULT18X18D.v``, :mod:`hdl_gen.dsp`); return the paths."""
        from .dsp import model_text

        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        v_path = directory / f"{self.name}.v"
        j_path = directory / f"{self.name}.json"
        v_path.write_text(self.verilog)
        j_path.write_text(self.meta_json)
        if "regmap" in self.meta:
            # a retunable core: <name>.rdl (SystemRDL) beside the Verilog, with the map's JSON
            # and, when peakrdl-cheader is installed, its C header
            from .regmap import Field, layout

            fields = [Field(f["name"], f["width"], f["signed"], f["init"])
                      for f in self.meta["tunable"]["fields"]]
            rmap = layout(fields, self.meta["regmap"]["addr_width"])
            extra = tuple(Path(p) for p in rmap.write_files(directory, self.name))
        else:
            extra = ()
        models = []
        for model in self.meta.get("sim_models", ()):
            models.append(directory / model)
            models[-1].write_text(model_text(model))
        return (v_path, j_path) + extra + tuple(models)

    @property
    def simulation_verilog(self) -> str:
        """The Verilog and the simulation models it needs (``meta["sim_models"]``) in one
        text, for a simulator (never for synthesis: the models stand for primitives)."""
        from .dsp import with_models

        return with_models(self.verilog)


@dataclasses.dataclass(frozen=True)
class Elaborated:
    """What a design's ``elaborate`` returns to :func:`build`.

    Attributes
    ----------
    top : wiring.Component
        The top component (with a ``latency`` property).
    name : str
        Its default module name (the design's name rule).
    parameters : dict
        The parameters written to the header and ``meta["parameters"]``.
    formats : dict
        Port name -> :class:`golden.formats.Q` or a format word (``"binary32"``) for every
        port of the signature besides the strobes.
    extra : dict
        Further meta entries (``stages``, ``plan``, ...).
    """

    top: wiring.Component
    name: str
    parameters: dict
    formats: dict
    extra: dict


@dataclasses.dataclass(frozen=True)
class Design:
    """One entry of :data:`REGISTRY`.

    A new generator option (declared in :mod:`hdl_gen.options`) is a keyword in
    :data:`_BUILD_OPTIONS` and in the ``options`` of every design that takes it; that design's
    ``elaborate`` then receives it (None when not given). A new design is one more entry.

    Attributes
    ----------
    key : str
        ``--design`` value.
    summary : str
        One line for the tables of the docs.
    name_rule : str
        The default module name, in words (see the module docstring).
    options : tuple of str
        The :func:`build` keywords it takes; any other one given is an error.
    elaborate : callable
        ``elaborate(**options) -> Elaborated``; options not given are None.
    """

    key: str
    summary: str
    name_rule: str
    options: tuple
    elaborate: object


def _stages_tag(stages, presets) -> str:
    for arch, cuts in presets.items():
        if tuple(stages) == tuple(cuts):
            return ARCH_TAGS[arch]
    tag = "_".join(stages) if stages else "comb"
    if len(tag) > 48:
        # many fine cuts: a short tag, the cuts are in the header and the JSON
        tag = "c" + hashlib.sha256(tag.encode()).hexdigest()[:8]
    return tag


def _check_fmax(arch, stages, fmax, target) -> bool:
    """Check fmax / target (one-line errors); True when the cuts are to be placed."""
    from .timing import TARGETS

    if fmax is None:
        if target is not None:
            raise ValueError("target applies with fmax only (the device the cuts are placed "
                             "for); give fmax too or leave target out")
        return False
    if arch != "pipeline":
        raise ValueError(f"fmax needs arch pipeline (the cuts are placed in the pipeline), "
                         f"not {arch!r}")
    if stages is not None:
        raise ValueError("give fmax (the generator places the cuts) or stages (placed by "
                         "hand), not both")
    if target not in TARGETS:
        raise ValueError(f"fmax needs target, one of {', '.join(TARGETS)}, not {target!r}")
    if isinstance(fmax, bool) or not isinstance(fmax, (int, float)) or \
            not 1 <= fmax <= 1000:
        raise ValueError(f"fmax must be a clock frequency in MHz in [1, 1000], not {fmax!r}")
    return True


def _fmax_tag(arch, fmax, target) -> str:
    """The ``<arch>`` tag of a placed machine's module name (``p100ecp5``)."""
    return f"{ARCH_TAGS[arch]}{fmax:g}{target}".replace(".", "p")


def module_name(design: str, *, arch_tag: str = "", n=None, t=None, spec_tag: str = "",
                width=None, frac_bits=None) -> str:
    """Default top-level module name of a design (see the module docstring)."""
    if design in ("tsfimm", "fuzzypi", "fuzzypi3"):
        return f"{design}_{arch_tag}_n{n}_t{t}{spec_tag}"
    if design == "fp2f":
        f = f"m{-frac_bits}" if frac_bits < 0 else str(frac_bits)
        return f"fp2f_w{width}_f{f}"
    if design == "fdiv":
        return "fdiv"
    if design == "f2fp":
        return f"f2fp_n{n}"
    raise ValueError(f"design must be one of {', '.join(DESIGNS)}, not {design!r}")


_VERILOG_KEYWORDS = frozenset("""
    always and assign automatic begin buf bufif0 bufif1 case casex casez cell cmos config
    deassign default defparam design disable edge else end endcase endconfig endfunction
    endgenerate endmodule endprimitive endspecify endtable endtask event for force forever fork
    function generate genvar highz0 highz1 if ifnone incdir include initial inout input instance
    integer join large liblist library localparam macromodule medium module nand negedge nmos
    nor noshowcancelled not notif0 notif1 or output parameter pmos posedge primitive pull0 pull1
    pulldown pullup pulsestyle_onevent pulsestyle_ondetect rcmos real realtime reg release repeat
    rnmos rpmos rtran rtranif0 rtranif1 scalared showcancelled signed small specify specparam
    strong0 strong1 supply0 supply1 table task time tran tranif0 tranif1 tri tri0 tri1 triand
    trior trireg unsigned use uwire vectored wait wand weak0 weak1 while wire wor xnor xor
    logic bit byte int shortint longint
""".split())


def check_name(name) -> str:
    """``name`` if it is a usable top-module (and file) name, else ValueError."""
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]{0,99}", name):
        raise ValueError(f"name must be a Verilog identifier (a letter or _, then letters, "
                         f"digits or _, at most 100 characters), not {name!r}")
    if name in _VERILOG_KEYWORDS:
        raise ValueError(f"name must not be a Verilog keyword, not {name!r}")
    return name


# -- the controllers ------------------------------------------------------------------------

def _arch_and_stages(arch, stages):
    if arch is None:
        arch = "oneshot"
    if arch not in ARCHS:
        raise ValueError(f"arch must be one of {', '.join(ARCHS)}, not {arch!r}")
    if isinstance(stages, str):
        stages = tuple(s for s in stages.split(",") if s)
    elif stages is not None:
        stages = tuple(stages)
    return arch, stages


# -- the systems a controller is built from -------------------------------------------------

@dataclasses.dataclass(frozen=True)
class _Source:
    """One controller as the generator builds it: the general system, the quotient its file
    means by default (``binary32`` for a v1 file and the paper's controller, the paper's
    FP2F/FDiv/F2FP; ``fixed`` for a v2 file, ``.fis``, ``.fll``), the canonical TOML its name
    hashes, whether it is the paper's controller itself (no ``_s<hash>`` in the name) and, for a
    v1 source, the v1 spec (its ``[pi]`` keys are checked in v1 terms)."""

    system: object
    divider: str
    text: str
    paper: bool = False
    v1: object = None


def _check_resolution(n, t):
    return (None if n is None else check_int("n", n, *N_RANGE),
            None if t is None else check_int("t", t, *T_RANGE))


def _v1_source(v1) -> _Source:
    v1.warn_saturation()
    return _Source(v1.system, "binary32", v1.text,
                   v1 == paper_v1(n=v1.system.n, t=v1.system.t), v1)


def _source(spec, n, t) -> _Source:
    """The :class:`_Source` of ``spec`` (None: the paper's controller; a V1Controller; a
    FuzzySystem; a v1 or v2 TOML file; :func:`golden.general.convert.load_controller`) at
    resolution ``n``, ``t`` (None: the spec's)."""
    n, t = _check_resolution(n, t)
    if spec is not None and not isinstance(spec, (str, Path, V1Controller, FuzzySystem)):
        raise TypeError(f"spec must be None, a V1Controller, a FuzzySystem or a TOML file "
                        f"path, not {spec!r}")
    loaded = load_controller(spec, n=n, t=t)
    if loaded.v1 is not None:
        return _v1_source(loaded.v1)
    return _Source(loaded.system, loaded.divider, to_toml(loaded.system))


def _joint_sources(spec, n, t) -> tuple:
    """The three joints of ``fuzzypi3``: one source per spec, or one spec with the robot
    scenario's torque limits per joint (:data:`golden.setpoints.TORQUE_LIMITS_NM`)."""
    if isinstance(spec, (list, tuple)):
        if len(spec) != 3:
            raise ValueError(f"spec for fuzzypi3 must be one spec or three, not {len(spec)}")
        sources = tuple(_source(s, n, t) for s in spec)
        v1 = tuple(s.v1 for s in sources)
        # the paper's scenario spelt out joint by joint is the paper's (no _s<hash>)
        paper = all(v1) and v1 == joint_specs(paper_v1(n=v1[0].system.n, t=v1[0].system.t))
        return tuple(dataclasses.replace(s, paper=paper) for s in sources)
    base = _source(spec, n, t)
    if base.v1 is not None:
        # one spec: vmin, vmax are the robot scenario's per joint, the rest must be given
        base.v1.require_pi("--design fuzzypi3 with one spec (its torque limits are the robot "
                           "scenario's)", keys=("kp", "ki", "ymax"))
        # the paper's controller's three joints are the paper's scenario (no _s<hash>)
        return tuple(dataclasses.replace(_v1_source(s), paper=base.paper)
                     for s in joint_specs(base.v1))
    if base.system.fuzzypi is None:
        return (base,) * 3
    return tuple(dataclasses.replace(base, system=dataclasses.replace(
        base.system, fuzzypi=dict(base.system.fuzzypi, vmin=lo, vmax=hi)))
        for lo, hi in TORQUE_LIMITS_NM)


def _check_divider(sources, divider) -> str:
    """``divider`` (None: the sources' default), refused in one line where it means nothing."""
    system = sources[0].system
    if divider is None:
        divider = sources[0].divider if system.defuzz == "wtaver" else "fixed"
    if divider not in DIVIDERS:
        raise ValueError(f"divider must be one of {', '.join(DIVIDERS)}, not {divider!r}")
    if divider == "binary32" and system.defuzz != "wtaver":
        raise ValueError(f"--divider {divider} applies to a wtaver system (its quotient); this "
                         f"system is {system.defuzz} (weighted sums, no quotient): leave "
                         f"--divider out")
    return divider


def _placement(tsf_plan, cplan, rules, target, fmax, divider, pi_fields=None):
    """:func:`hdl_gen.timing.place` of the machine's own statement of its segments (the
    active-rule one with ``rules="active"``, where its precondition holds), the IPM of a
    Fuzzy-PI (``cplan``; ``pi_fields``: its gains are fields) before its input register."""
    from .timing import model, place

    if rules == "active":
        from .general_active import active_general_segments

        segments = active_general_segments(tsf_plan, target, divider)
    else:
        from .general_timing import general_segments

        segments = general_segments(tsf_plan, target, divider=divider)
    if cplan is not None:
        from .ipm import with_ipm

        from .general_timing import tile_bits

        segments = with_ipm(segments, cplan, model(target), pi_fields, tile_bits(target))
    return place(segments, target=target, fmax_mhz=fmax)


def place_controller(design="tsfimm", *, spec=None, n=None, t=None, rules="all",
                     divider=None, target, fmax):
    """The placement (:class:`hdl_gen.timing.Placement`) that ``build`` makes for ``design``
    (``tsfimm``, ``fuzzypi`` or ``fuzzypi3``) of ``spec`` at ``fmax`` MHz on ``target``, without
    elaborating it."""
    from golden.general.plan import make_general_plan, make_system_plan

    sources = _joint_sources(spec, n, t) if design == "fuzzypi3" else (_source(spec, n, t),)
    divider = _check_divider(sources, divider)
    if design == "tsfimm":
        return _placement(make_general_plan(sources[0].system), None, rules, target, fmax,
                          divider)
    cplan = make_system_plan(sources[0].system)
    return _placement(cplan.tsfim, cplan, rules, target, fmax, divider)


def _layout(placement) -> dict:
    """The layout choices of a machine (its ``target`` and ``reset`` parameters): none without
    a placement; placed for a clock, its placement's target (ECP5: multiplier tiles for its
    18 x 18 blocks) and the reset of the control registers only (hdl_gen.pipeline)."""
    if placement is None:
        return {"target": None, "reset": "all"}
    return {"target": placement.target, "reset": "control"}


def _names(design, sources, divider, rules, arch, stages, presets, placement, fmax, target):
    """``(arch_tag, spec_tag, spec_hash)`` of a controller's module name."""
    if placement is not None:
        arch_tag = _fmax_tag(arch, fmax, target)
    elif stages is None or tuple(stages) == presets[arch]:
        arch_tag = ARCH_TAGS[arch]
    elif design == "tsfimm":
        arch_tag = _stages_tag(stages, presets)
    else:
        arch_tag = f"{ARCH_TAGS[arch]}_{_stages_tag(stages, presets) if stages else 'comb'}"
    if divider != sources[0].divider and sources[0].system.defuzz == "wtaver":
        arch_tag += "_fx" if divider == "fixed" else "_b32"
    spec_hash = hashlib.sha256("".join(s.text for s in sources).encode()).hexdigest()[:8]
    spec_tag = "" if all(s.paper for s in sources) else f"_s{spec_hash}"
    if rules == "active":
        # the all-rule machine keeps its name; the active one says so
        spec_tag += "_active"
    return arch_tag, spec_tag, spec_hash


def _parameters(design, arch, sources, spec_hash, stages, divider, rules):
    system = sources[0].system
    params = {"design": design, "arch": arch, "n": system.n, "t": system.t, "k": system.k,
              "outputs": len(system.outputs), "rules": len(system.rules),
              "tnorm": system.tnorm, "defuzz": system.defuzz,
              "spec": "paper" if all(s.paper for s in sources) else spec_hash,
              "stages": list(stages)}
    if system.defuzz == "wtaver":
        params["divider"] = divider
    if rules == "active":
        params["rule_set"] = "active"
    return params


def _placement_meta(params, extra, placement, cplan=None, parallel_im=True):
    if placement is None:
        return
    params.update(fmax_mhz=placement.fmax_mhz, target=placement.target)
    extra["placement"] = placement.as_meta()
    if cplan is not None:
        from .im import im_delay

        extra["placement"]["estimated_im_loop_ns"] = round(
            im_delay(cplan, placement.target, parallel_im), 3)


def _check_tunable(tunable) -> str:
    """``tunable`` (None: ``none``), refused in one line where it is not built."""
    from golden.general.tunable import BUILT, TUNABLE

    tunable = "none" if tunable is None else tunable
    if tunable not in TUNABLE:
        raise ValueError(f"tunable must be one of {', '.join(TUNABLE)}, not {tunable!r}")
    if tunable == "none":
        return tunable
    if tunable not in BUILT:
        raise ValueError(f"--tunable {tunable} (the MF breakpoints and PI gains too) is not "
                         f"built yet; --tunable consequents retunes the consequents and "
                         f"weights")
    return tunable


def _tunable_meta(tunable, plan, top, rules, params, extra, formats) -> None:
    """The sidecar entries of a retunable core (``tunable`` not ``none``): ``tunable`` (kind,
    switch interval, formats, structure, fields) and ``regmap``; ``top`` holds the bank
    (``top.regbank``, or that of its TS-FIM, ``top.tsfimm.regbank``)."""
    if tunable == "none":
        return
    from golden.general.tunable import structure

    from .regbank import AXIL_PORTS

    params["tunable"] = tunable
    bank = getattr(top, "regbank", None) or top.tsfimm.regbank
    extra["tunable"] = {
        "kind": tunable, "rule_set": rules or "all",
        "switch_interval": bank.switch_interval,
        "formats": plan.tunable.to_dict(), "structure": structure(plan),
        "fields": [{"name": f.name, "width": f.width, "signed": f.signed, "init": f.init}
                   for f in bank.fields]}
    extra["regmap"] = bank.regmap.to_dict()
    formats.update({pname: "axi4-lite" for pname, _, _ in AXIL_PORTS})


def _plan_for(system, tunable):
    """The TS-FIM plan of ``system``: the spec's own formats (``tunable`` ``none``), or those
    of a retunable core (:func:`golden.general.tunable.tunable_plan`)."""
    from golden.general.plan import make_general_plan

    if tunable == "none":
        return make_general_plan(system)
    from golden.general.tunable import tunable_formats, tunable_plan

    return tunable_plan(system, tunable_formats(system, tunable))


def _tsfimm(*, arch, n, t, spec, stages, rules, divider, fmax, target, tunable=None):
    """The TS-FIM of any system: :class:`hdl_gen.general.GeneralTSFIM`, or
    :class:`hdl_gen.general_active.ActiveGeneralTSFIM` with ``rules="active"``; with
    ``tunable="consequents"`` the retunable core of docs/tunable.md."""
    from golden.general.model import divider_violation

    from .general import GeneralTSFIM, general_presets
    from .general_active import ActiveGeneralTSFIM
    from .general_meta import general_meta, general_summary

    arch, stages = _arch_and_stages(arch, stages)
    placed = _check_fmax(arch, stages, fmax, target)
    tunable = _check_tunable(tunable)
    source = _source(spec, n, t)
    system = source.system
    divider = _check_divider((source,), divider)
    plan = _plan_for(system, tunable)
    why = divider_violation(plan, divider)
    if why:
        raise ValueError(why)
    placement = _placement(plan, None, rules, target, fmax, divider) if placed else None
    if placement is not None:
        stages = placement.stages
    if stages is not None and len(stages) == 0:
        raise ValueError("stages must hold at least one cut for a generated tsfimm top "
                         "(it needs a clock)")
    cls = ActiveGeneralTSFIM if rules == "active" else GeneralTSFIM
    # the active machine's precondition gives its one-line reason when it fails
    top = cls(plan=plan, arch=arch, stages=stages, divider=divider, **_layout(placement))
    arch_tag, spec_tag, spec_hash = _names("tsfimm", (source,), divider, rules, arch,
                                           top.stages, general_presets(plan, divider),
                                           placement, fmax, target)
    if tunable != "none":
        spec_tag += "_tc" if tunable == "consequents" else "_ta"
    params = _parameters("tsfimm", arch, (source,), spec_hash, top.stages, divider, rules)
    extra = {"stages": list(top.stages), "plan": general_summary(plan, top),
             "multipliers": top.multipliers, "general": general_meta(system, plan, top),
             "spec_toml": [to_toml(system)]}
    if rules == "active":
        params["active_cells"] = top.cells
        extra["general"].update(rule_set="active", active_cells=top.cells,
                                dense_multipliers=top.dense_multipliers)
    _placement_meta(params, extra, placement)
    x = Q(1, top.view.n, True)
    formats = {f"x{i}": x for i in range(top.view.k)}
    formats.update({p: x for p in top.output_ports})
    _tunable_meta(tunable, plan, top, rules, params, extra, formats)
    return Elaborated(top=top, parameters=params, extra=extra, formats=formats,
                      name=module_name("tsfimm", arch_tag=arch_tag, n=system.n, t=system.t,
                                       spec_tag=spec_tag))


def _fuzzypi(*, arch, n, t, spec, stages, rules, divider, fmax, target, channels,
             tunable=None):
    from golden.general.spec_toml import pi_channels

    tunable = _check_tunable(tunable)
    from .channels import check_channels

    source = _source(spec, n, t)
    if source.v1 is not None:
        source.v1.require_pi("a Fuzzy-PI design (--design fuzzypi)")
    if channels is None:
        # [[fuzzypi.channels]] entries give the count (one per channel)
        per = pi_channels(source.system.fuzzypi)
        channels = 1 if per is None else len(per)
    channels = check_channels(channels)
    return _controller("fuzzypi", (source,), arch=arch, stages=stages, rules=rules,
                       divider=divider, fmax=fmax, target=target, channels=channels,
                       tunable=tunable)


def _joints_as_channels(sources) -> _Source:
    """The three joints of ``fuzzypi3`` as one system with three ``[[fuzzypi.channels]]``
    entries (each joint's vmin, vmax, and any other key in which it differs from joint 0):
    the source of ``--design fuzzypi3 --channels 3``."""
    from golden.general.plan import fuzzypi_violation

    base = sources[0]
    for s in sources:
        why = fuzzypi_violation(s.system)
        if why:
            raise ValueError(why)
    for j, s in enumerate(sources):
        if s.system != base.system:
            raise ValueError(f"--design fuzzypi3 --channels 3: joint {j}'s system differs from "
                             f"joint 0's in more than its [fuzzypi] values; one core serves "
                             f"the three joints with one TS-FIM")
    pi0 = base.system.fuzzypi
    entries = tuple({k: s.system.fuzzypi[k] for k in PI_KEYS
                     if k in ("vmin", "vmax") or s.system.fuzzypi[k] != pi0[k]}
                    for s in sources)
    pi = {k: pi0[k] for k in PI_KEYS} | {"channels": entries}
    system = dataclasses.replace(base.system, fuzzypi=pi)
    return _Source(system, base.divider, "".join(s.text for s in sources),
                   all(s.paper for s in sources))


def _fuzzypi3(*, arch, n, t, spec, stages, rules, divider, fmax, target, channels,
              tunable=None):
    """The three joints of the robot scenario on one time-multiplexed core
    (:class:`hdl_gen.channels.ChannelFuzzyPI` with three channels, docs/channels.md)."""
    tunable = _check_tunable(tunable)
    sources = _joint_sources(spec, n, t)
    for s in sources:
        if s.v1 is not None:
            s.v1.require_pi("a Fuzzy-PI design (--design fuzzypi3)")
    if channels not in (None, 3):
        raise ValueError(f"--channels for --design fuzzypi3 must be 3 (the three joints on one "
                         f"time-multiplexed core), not {channels}; separate controllers are "
                         f"--design fuzzypi, one core each")
    return _controller("fuzzypi3", (_joints_as_channels(sources),), arch=arch, stages=stages,
                       rules=rules, divider=divider, fmax=fmax, target=target, channels=3,
                       tunable=tunable)


def _pi_fields(tunable, plans, channels):
    """The :class:`golden.general.tunable.PIFormats` of a Fuzzy-PI of ``channels`` channels
    (``plans``: one per channel) with ``--tunable all``, else None: its kp, ki, vmin, vmax are
    fields too (a channel core's kp, ki: one pair per channel or one for all;
    docs/tunable.md)."""
    if tunable != "all":
        return None
    from golden.general.tunable import pi_formats
    from golden.plan import channel_im_plan

    return pi_formats(plans[0]) if channels == 1 else \
        pi_formats(plans, channel_im_plan(p.im for p in plans))


def _controller(design, sources, *, arch, stages, rules, divider, fmax, target, channels=1,
                tunable="none"):
    """``fuzzypi`` / ``fuzzypi3`` around a system with two inputs and one output
    (docs/fuzzypi.md): :class:`hdl_gen.fuzzypi.FuzzyPI` on the general machine;
    ``channels`` > 1: :class:`hdl_gen.channels.ChannelFuzzyPI` (docs/channels.md);
    ``tunable``: a one-channel controller whose TS-FIM is retunable (docs/tunable.md)."""
    from golden.general.model import divider_violation
    from golden.general.plan import make_channel_plans

    from .fuzzypi import FuzzyPI, fuzzypi_presets
    from .general_meta import general_meta, general_summary

    arch, stages = _arch_and_stages(arch, stages)
    placed = _check_fmax(arch, stages, fmax, target)
    divider = _check_divider(sources, divider)
    # one plan per channel (their own vmin, vmax from [[fuzzypi.channels]])
    (source,) = sources
    plans = make_channel_plans(source.system, channels) if channels > 1 \
        else make_channel_plans(source.system)
    if tunable != "none":
        # the TS-FIM in a retunable core's formats; the IPM and the IM keep the spec's
        plans = tuple(dataclasses.replace(p, tsfim=_plan_for(source.system, tunable))
                      for p in plans)
    for cp in plans:
        why = divider_violation(cp.tsfim, divider)
        if why:
            raise ValueError(why)
    pi_fields = _pi_fields(tunable, plans, channels)
    placement = _placement(plans[0].tsfim, plans, rules, target, fmax, divider, pi_fields) \
        if placed else None
    if placement is not None:
        stages = placement.stages
    kw = dict(arch=arch, stages=stages, rules=rules or "all", divider=divider,
              **_layout(placement))
    if channels > 1:
        from .channels import ChannelFuzzyPI

        top = ChannelFuzzyPI(plan=plans, channels=channels, pi_fields=pi_fields, **kw)
    else:
        top = FuzzyPI(plan=plans[0], pi_fields=pi_fields, **kw)
    system = source.system
    arch_tag, spec_tag, spec_hash = _names(design, sources, divider, rules, arch, stages,
                                           fuzzypi_presets(plans[0], divider), placement,
                                           fmax, target)
    if channels > 1:
        arch_tag += f"_c{channels}"
    if tunable != "none":
        spec_tag += "_tc" if tunable == "consequents" else "_ta"
    params = _parameters(design, arch, sources, spec_hash, top.stages, divider, rules)
    if channels > 1:
        params["channels"] = channels
    extra = {"stages": list(top.stages),
             "plan": dict(general_summary(plans[0].tsfim, top.tsfimm), **plans[0].summary()),
             "multipliers": top.tsfimm.multipliers,
             "system": general_meta(system, plans[0].tsfim, top.tsfimm),
             "spec_toml": [to_toml(system)]}
    # the IM loop estimate is that of the one-channel machine's parallel IM; a channel core's
    # loop (a channel that follows itself) is a stage of its placement's estimate
    loop = top.im_loop_delay(placement.target) if placement and channels > 1 else None
    if loop is not None:
        from .timing import with_loop

        placement = with_loop(placement, "im_loop", loop)
    _placement_meta(params, extra, placement, plans[0] if channels == 1 else None,
                    parallel_im=pi_fields is None or channels > 1 or top.im.latency == 2)
    if loop is not None:
        extra["placement"]["estimated_im_loop_ns"] = round(loop, 3)
    formats = {}
    if channels > 1:
        extra.update(channels=channels, state_memory=top.state_memory,
                     clear_cycles=top.clear_cycles)
        cim = top.im_plan
        if not cim.uniform:
            # the table read by the channel tag at the IM (docs/fuzzypi.md)
            extra["channel_limits"] = {"vmin_q": list(cim.vmin_q), "vmax_q": list(cim.vmax_q),
                                       "r": str(cim.im.r)}
        gains = top.ipm.gains
        if max(gains.lanes) > 1:
            # the channels' own kp, ki: one shift-add network per distinct gain, selected by
            # the channel (docs/channels.md)
            extra["channel_gains"] = {"kp_q": [p.ipm.kp_q for p in plans],
                                      "ki_q": [p.ipm.ki_q for p in plans],
                                      "kp_networks": gains.lanes[0],
                                      "ki_networks": gains.lanes[1]}
        formats.update(in_ch="channel", out_ch="channel", in_ready="bit",
                       ysp=plans[0].ipm.y, y=plans[0].ipm.y, r=cim.im.r)
    else:
        formats.update(ysp=plans[0].ipm.y, y=plans[0].ipm.y, r=plans[0].im.r)
    _tunable_meta(tunable, plans[0].tsfim, top, rules, params, extra, formats)
    if pi_fields is not None:
        extra["tunable"]["pi"] = pi_fields.to_dict()
    return Elaborated(top=top, parameters=params, extra=extra, formats=formats,
                      name=module_name(design, arch_tag=arch_tag, n=system.n, t=system.t,
                                       spec_tag=spec_tag))



# -- the binary32 units ---------------------------------------------------------------------

def _unit(unit, name, params, formats):
    return Elaborated(top=RegisteredUnit(unit=unit), name=name, parameters=params,
                      formats=formats, extra={"stages": None})


def _fp2f(*, n, t, spec, width, frac_bits):
    from .float32 import FP2F

    if width is None or frac_bits is None:
        if n is None or t is None or width is not None or frac_bits is not None:
            raise ValueError("fp2f needs width and frac_bits (or n and t: then the "
                             "numerator format of the paper's controller is used)")
        from golden.general.plan import make_general_plan

        num = make_general_plan(_source(spec, n, t).system).outputs[0].num
        width, frac_bits = num.width, num.frac_bits
    elif spec is not None:
        raise ValueError("give fp2f width and frac_bits or a spec, not both")
    width = check_int("width", width, 2, 128)
    frac = check_int("frac_bits", frac_bits, width - 128, 126)
    return _unit(FP2F(width=width, frac_bits=frac), module_name("fp2f", width=width,
                                                                frac_bits=frac),
                 {"design": "fp2f", "width": width, "frac_bits": frac},
                 {"value": Q(width - frac, frac, True), "result": "binary32"})


def _fdiv():
    from .float32 import FDiv

    return _unit(FDiv(), module_name("fdiv"), {"design": "fdiv"},
                 {"a": "binary32", "b": "binary32", "q": "binary32"})


def _f2fp(*, n):
    from .float32 import F2FP

    n = check_int("n", n, *N_RANGE)
    return _unit(F2FP(n=n), module_name("f2fp", n=n), {"design": "f2fp", "n": n},
                 {"f": "binary32", "value": Q(1, n, True)})


_CONTROLLER_OPTIONS = ("arch", "n", "t", "spec", "stages", "rules", "divider", "fmax", "target",
                       "tunable")

#: The designs :func:`build` knows, by ``--design`` value.
REGISTRY = {d.key: d for d in (
    Design("tsfimm", "the TS-FIM module: x0, x1 -> vd", "tsfimm_<arch>_n<N>_t<T>[_s<hash>]",
           _CONTROLLER_OPTIONS, _tsfimm),
    Design("fuzzypi", "the Fuzzy-PI controller: IPM, TS-FIMM, IM; ysp, y -> r (--channels C: "
                      "C controllers on one core, in_ch, ysp, y -> out_ch, r)",
           "fuzzypi_<arch>[_c<C>]_n<N>_t<T>[_s<hash>]", _CONTROLLER_OPTIONS + ("channels",),
           _fuzzypi),
    Design("fuzzypi3", "the three joints of the robot scenario on one time-multiplexed "
                       "Fuzzy-PI core (fuzzypi --channels 3 with the scenario's torque limits "
                       "per joint): in_ch, ysp, y -> out_ch, r",
           "fuzzypi3_<arch>_c3_n<N>_t<T>[_s<hash>]", _CONTROLLER_OPTIONS + ("channels",),
           _fuzzypi3),
    Design("fp2f", "fixed point to binary32, output registered", "fp2f_w<W>_f<F>",
           ("n", "t", "spec", "width", "frac_bits"), _fp2f),
    Design("fdiv", "binary32 division, output registered", "fdiv", (), _fdiv),
    Design("f2fp", "binary32 to [s(N+1).N], output registered", "f2fp_n<N>", ("n",), _f2fp),
)}
#: Designs :func:`build` knows.
DESIGNS = tuple(REGISTRY)


def _port_meta(name, direction, width, fmt, signed_=False) -> dict:
    return {"name": name, "direction": direction, "width": width, "signed": signed_,
            "format": fmt}


def _signature_ports(top, formats) -> list:
    """The meta's port list: clk, rst, then the signature's inputs, then its outputs."""
    ports = {"in": [], "out": []}
    for pname, member in top.signature.members.items():
        if not member.is_port or member.dimensions:
            raise RuntimeError(f"top port {pname!r} must be a plain port")
        shape = Shape.cast(member.shape)
        direction = "in" if member.flow == wiring.In else "out"
        fmt = "bit" if pname in ("in_valid", "out_valid") else formats.get(pname)
        if isinstance(fmt, Q):
            if (fmt.width, fmt.signed) != (shape.width, shape.signed):
                raise RuntimeError(f"port {pname!r} is {shape!r}, its plan format {fmt}")
            fmt = fmt.paper_name
        elif fmt is None:
            raise RuntimeError(f"port {pname!r} has no format")
        ports[direction].append(_port_meta(pname, direction, shape.width, fmt, shape.signed))
    for strobe, direction in (("in_valid", "in"), ("out_valid", "out")):
        if not ports[direction] or ports[direction][0]["name"] != strobe:
            raise RuntimeError(f"the top's first {direction}put must be {strobe}")
    return ([_port_meta("clk", "in", 1, "clock"), _port_meta("rst", "in", 1, "reset")]
            + ports["in"] + ports["out"])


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


def _given_options(entry, design, kw, **named) -> dict:
    """Every build option given, checked: known (``frac`` is ``frac_bits``), and taken by
    ``design``."""
    if "frac" in kw:
        if kw.get("frac_bits") is not None:
            raise TypeError("give frac or frac_bits, not both")
        kw["frac_bits"] = kw.pop("frac")
    unknown = sorted(set(kw) - set(_BUILD_OPTIONS))
    if unknown:
        raise TypeError(f"{design} takes no parameter {unknown[0]!r}")
    given = dict(kw, **named)
    for key in _BUILD_OPTIONS:
        if given.get(key) is not None and key not in entry.options:
            raise ValueError(f"{key} does not apply to {design} (got {given[key]!r}); "
                             f"leave it out")
    return given


def build(design: str, arch: str | None = None, *, n: int | None = None, t: int | None = None,
          spec=None, stages=None, name: str | None = None, interface: str | None = None,
          **kw) -> Generated:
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
    spec : None, V1Controller, FuzzySystem or path
        The controller; None for the paper's controller (docs/spec.md §3); a v1 or v2 TOML file
        or object, loaded into the one system model. ``n``/``t`` override its
        resolutions. For fuzzypi3 one spec (used for the three joints with the torque limits
        of the robot scenario, :func:`golden.setpoints.joint_specs`) or a sequence of three.
    stages : sequence of str or None
        Explicit register cuts of the TS-FIM (its ``cuts``; the Fuzzy-PI tops also take the
        IPM's ``ipm_e``, ``ipm_p`` first).
    divider : str
        tsfimm, fuzzypi, fuzzypi3 of a wtaver system: ``"binary32"`` or ``"fixed"`` (default:
        binary32 for the paper's controller and a v1 spec, fixed for a v2 or imported system).
    fmax, target : float, str
        With ``arch="pipeline"``: place the cuts for a clock of ``fmax`` MHz on ``target``
        (``"xc6v"`` or ``"ecp5"``) with :func:`hdl_gen.timing.place`; the placement goes to
        ``meta["placement"]``.
    rules : str or None
        tsfimm, fuzzypi, fuzzypi3: ``"all"`` (default) or ``"active"``
        (:class:`hdl_gen.general_active.ActiveGeneralTSFIM`, where its precondition holds; the
        default module name ends in ``_active``).
    name : str or None
        Top-level module name (and file stem); default: the design's name rule (see the
        module docstring).
    width, frac_bits : int
        fp2f only: input width and fractional bits (default: the numerator format of the
        plan at ``n``, ``t``).
    interface : str
        ``"flat"`` (default: clk, rst, in_valid, out_valid and the data ports) or ``"axis"``
        (tsfimm, fuzzypi, fuzzypi3, a general system too: AXI4-Stream,
        :class:`hdl_gen.axis.AxisWrapper`, the data ports in signature order, each
        sign-extended to whole bytes, the first lowest; the module name gets ``_axis``).

    Returns
    -------
    Generated

    Raises
    ------
    ValueError, TypeError
        An unknown design, an option the design does not take, or a value out of range.
    """
    entry = REGISTRY.get(design)
    if entry is None:
        raise ValueError(f"design must be one of {', '.join(DESIGNS)}, not {design!r}")
    given = _given_options(entry, design, kw, arch=arch or None, n=n, t=t, spec=spec,
                           stages=stages)
    if name is not None:
        check_name(name)
    from .axis import check_interface, wrap

    interface = check_interface(design, "flat" if interface is None else interface,
                                channels=given.get("channels") or 1)
    from . import progress

    with progress.phase(f"planning {design}", size_known=False):
        made = entry.elaborate(**{key: given.get(key) for key in entry.options})
    top = made.top
    if top.latency < 1:
        raise RuntimeError(f"{design}: a generated top must be clocked (latency >= 1)")
    ports = _signature_ports(top, made.formats)
    parameters, extra = made.parameters, made.extra
    default_name = made.name
    if interface == "axis":
        data_ports = [q for q in ports if q["name"] not in ("clk", "rst", "in_valid", "out_valid")]
        top, default_name, parameters, ports, extra = wrap(top, made.name, parameters, data_ports,
                                                           extra)
    name = default_name if name is None else name
    text = _to_verilog(top, name, parameters.get("rules"))
    meta = {"generator": "hdl_gen", "version": __version__, "amaranth": amaranth.__version__,
            "name": name, "design": design, "parameters": parameters,
            "latency": top.latency, "initiation_interval": 1, "ports": ports}
    meta.update(extra)
    from .dsp import sim_models

    if sim_models(text):
        # primitives without a simulation model in the simulators (hdl_gen.dsp)
        meta["sim_models"] = list(sim_models(text))
    return Generated(name=name, verilog=_header(name, meta) + _clean_banner(text), meta=meta)


def _to_verilog(top, name: str, rules) -> str:
    """The Verilog of ``top`` as module ``name``, the registered multipliers' primitives
    instantiated (:func:`hdl_gen.dsp.primitives`) and the kept registers marked, with
    progress (``rules``: the rule count, for the progress line)."""
    from . import progress
    from .dsp import primitives
    from .pipeline import keep_registers

    with primitives(), progress.phase(f"elaboration and Verilog conversion of {name}"
                           + (f" ({rules:,} rules)" if isinstance(rules, int) else ""),
                           is_large=progress.large(rules)):
        return keep_registers(verilog.convert(top, name=name, emit_src=False))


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
