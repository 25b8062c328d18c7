"""The golden model of the generator options given to ``python -m tb.bulk``.

The bulk harness takes every generator option (:mod:`hdl_gen.options`). Each one reaches the
golden model or is shown not to change the function:

- ``n``, ``t``, ``spec`` make the system (a v2 spec, or the general form of a v1 spec or of
  the paper's controller) whose plan the golden model evaluates;
- ``design`` chooses the golden function (``golden.general.model.evaluate`` for a TS-FIMM;
  ``golden.fuzzypi.run`` for a Fuzzy-PI, ``run_channels`` for one with
  ``channels`` > 1); ``arch``, ``stages``, ``fmax`` and ``target`` only place registers, and the harness
  takes the latency from the generator's meta data; ``name`` only names the module; ``rules``
  chooses how the rules are computed, with the same output bit for bit by its definition (the
  bulk check is what tests that claim);
- ``interface`` must be ``flat`` (the harness drives clk, rst, in_valid, out_valid);
- any other option is passed by name to that golden function when its signature has a keyword
  of that name; otherwise :class:`UnknownOption` is raised: the comparison would be a guess.

Every TS-FIMM is a general system (the generator's meta data has a ``general`` entry): it is
evaluated by ``golden.general.model.evaluate`` on every output port (``vd`` or ``vd_<name>``)
with the generator's ``divider`` (``fixed``, or ``binary32`` for a ``wtaver`` system), and the
system built here is checked against the one the generator wrote into its meta data
(``spec_toml``), so the two sides cannot silently model different systems. A
``fuzzypi``/``fuzzypi3`` (a ``system`` entry) runs ``golden.fuzzypi.run`` (``run_channels``) on
``golden.general.plan.make_system_plan`` of the v2 texts of ``spec_toml``, with the generator's
divider.
"""

from __future__ import annotations

import dataclasses
import inspect

import numpy as np

__all__ = ["SPEC_OPTIONS", "PLACEMENT_OPTIONS", "FIXED_OPTIONS", "UnknownOption", "GoldenConfig",
           "golden_config", "respond"]

#: Options that make the spec the golden model evaluates.
SPEC_OPTIONS = ("n", "t", "spec")
#: Options that do not change the function the golden model computes: register placement (the
#: latency comes from the meta data), the module name, and ``rules`` (``active`` computes only
#: the rules that can fire, the same output bit for bit by definition; this check tests it).
PLACEMENT_OPTIONS = ("design", "arch", "stages", "fmax", "target", "name", "rules")
#: Options with the only value the harness can drive.
FIXED_OPTIONS = {"interface": "flat"}
#: ``tunable``: the harness leaves the AXI4-Lite slave of a retunable core idle, so the core
#: computes with its power-up parameters, the spec's; its outputs must then be those of the
#: ``none`` machine, bit for bit, and this check tests it (the golden side is the ``none``
#: model; docs/tunable.md).
UNTOUCHED_OPTIONS = ("tunable",)


class UnknownOption(ValueError):
    """A generator option the golden model does not know."""


def _golden_function(design: str, channels: int = 1):
    from golden import fuzzypi

    return fuzzypi.run_channels if channels > 1 else fuzzypi.run


@dataclasses.dataclass(frozen=True)
class GoldenConfig:
    """What the golden side needs: the design, its plans and extra golden keywords.

    Picklable, so that worker processes can evaluate chunks.
    """

    design: str
    plans: tuple
    extra: tuple = ()

    @property
    def stateful(self) -> bool:
        """The controllers carry state (E_prev, R_prev) from sample to sample."""
        return self.design in ("fuzzypi", "fuzzypi3")

    @property
    def channels(self) -> int:
        """C of a ``--channels C`` Fuzzy-PI (its ``in_ready`` is 0 for C cycles after a
        reset), 1 otherwise."""
        return int(dict(self.extra).get("channels", 1))


def golden_config(kwargs: dict, meta: dict) -> GoldenConfig:
    """The golden side of the generator keywords ``kwargs`` (``generator_kwargs``).

    Parameters
    ----------
    kwargs : dict
        Keywords of :func:`hdl_gen.generate.build`, ``design`` included.
    meta : dict
        The generator's meta data of the same keywords (its ``spec_toml`` is compared with
        the spec built here).
    """
    design = kwargs["design"]
    if "general" in meta:
        return _general_config(kwargs, meta)
    if design not in ("tsfimm", "fuzzypi", "fuzzypi3"):
        raise UnknownOption(f"design must be tsfimm, fuzzypi or fuzzypi3 for the bulk "
                            f"harness, not {design!r}")
    if design == "tsfimm" or "system" not in meta:
        raise UnknownOption("the generator's meta data has neither a 'general' entry (a TS-FIMM) "
                            "nor a 'system' entry (a Fuzzy-PI); refusing to compare")
    # the generator's count (a spec's [[fuzzypi.channels]] entries give it without --channels)
    channels = int(meta.get("channels", 1))
    if kwargs.get("channels") not in (None, channels):
        raise UnknownOption(f"--channels {kwargs['channels']}: the generator built "
                            f"{channels} channel(s); refusing to compare")
    func = _golden_function(design, channels)
    accepted = inspect.signature(func).parameters
    extra = []
    for key, value in sorted(kwargs.items()):
        if key in SPEC_OPTIONS or key in PLACEMENT_OPTIONS:
            continue
        if key == "channels":
            continue                    # from the meta data, below
        if key in UNTOUCHED_OPTIONS:
            continue                    # an idle bus: the spec's own controller
        if key in FIXED_OPTIONS:
            if value != FIXED_OPTIONS[key]:
                raise UnknownOption(f"--{key} {value}: the bulk harness drives the "
                                    f"{FIXED_OPTIONS[key]} ports only")
            continue
        if key in accepted and key not in ("plan", "plans", "output"):
            extra.append((key, value))
            continue
        raise UnknownOption(
            f"generator option {key!r} (= {value!r}) is not known to the golden model "
            f"({func.__module__}.{func.__name__} has no keyword {key!r}); tb.bulk will not "
            "guess what it changes: leave it out, or give the golden model that option first")
    # the plans of the v2 texts the generator states, the TS-FIM with the generator's divider
    # (fixed unless given)
    from golden.general.spec_toml import loads_system
    from golden.general.plan import make_channel_plans

    if channels > 1:
        # one plan per channel, with its own constants ([[fuzzypi.channels]])
        (text,) = meta["spec_toml"]
        plans = make_channel_plans(loads_system(text), channels)
    else:
        plans = tuple(make_channel_plans(loads_system(text))[0] for text in meta["spec_toml"])
    extra = [(k, v) for k, v in extra if k != "divider"]
    if channels > 1:
        extra.append(("channels", channels))
    extra.append(("divider", meta["parameters"].get("divider", "fixed")))
    return GoldenConfig(design=design, plans=plans, extra=tuple(sorted(extra)))


def _general_config(kwargs: dict, meta: dict) -> GoldenConfig:
    """The golden side of a general system: ``plans = (GeneralPlan,)``, ``extra``
    ``(("ports", output port names in output order), ("divider", divider))``."""
    import warnings

    from golden.general.convert import load_controller
    from golden.general.spec_toml import to_toml
    from golden.spec import SpecWarning
    from tb.tsfim_golden import make_plan, output_ports

    for key, value in sorted(kwargs.items()):
        if key in SPEC_OPTIONS or key in PLACEMENT_OPTIONS or value is None:
            continue
        if key in FIXED_OPTIONS and value == FIXED_OPTIONS[key]:
            continue
        if key == "divider" and value in ("fixed", "binary32"):
            continue
        if key in UNTOUCHED_OPTIONS:
            continue
        raise UnknownOption(f"generator option {key!r} (= {value!r}) is not known to the "
                            f"general golden model (golden.general.model.evaluate); leave it out")
    spec, n, t = kwargs.get("spec"), kwargs.get("n"), kwargs.get("t")
    if spec is None and (n is None or t is None):
        raise UnknownOption("--n and --t are needed for the paper's controller "
                            "(or give --spec FILE)")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        # the generator's loader: the quotient the source means (binary32 for a v1 controller)
        loaded = load_controller(spec, n=n, t=t)
    system = loaded.system
    if list(meta.get("spec_toml", ())) != [to_toml(system)]:
        raise UnknownOption("the generator's system (meta spec_toml) differs from the system "
                            "the golden side built from the same options; refusing to compare")
    divider = kwargs.get("divider") or (loaded.divider if system.defuzz == "wtaver" else "fixed")
    stated = meta["general"].get("divider") or "fixed"
    if system.defuzz == "wtaver" and divider != stated:
        raise UnknownOption(f"the generator's divider (meta: {stated}) differs from --divider "
                            f"{divider}; refusing to compare")
    return GoldenConfig(design="general", plans=(make_plan(system),),
                        extra=(("ports", tuple(output_ports(system))), ("divider", divider)))


def respond(cfg: GoldenConfig, valid: np.ndarray, inputs: dict, state=None):
    """Golden response of every input cycle of a chunk.

    For each input cycle ``c``: ``valid[c]`` (the sample shows with ``out_valid = 1``) and the
    value every output must hold ``latency`` edges later: the TS-FIMM's ``vd`` (0 on an invalid
    slot, docs/numerics.md), the controllers' ``r`` (the last R, held between valid samples).

    Parameters
    ----------
    cfg : GoldenConfig
    valid : bool array, shape (C,)
        Input cycles with ``in_valid = 1`` and no reset.
    inputs : dict
        Port name -> int64 array, shape (C,).
    state : None or the controllers' state (carried from chunk to chunk)

    Returns
    -------
    (outputs, state)
        ``outputs``: port name -> int64 array of shape (C,); ``state`` for the next chunk.
    """
    from golden import fuzzypi

    if cfg.design == "general":
        from golden.general.model import evaluate

        plan, extra = cfg.plans[0], dict(cfg.extra)
        ports = extra["ports"]
        vd = np.zeros((valid.shape[0], len(ports)), dtype=np.int64)
        idx = np.flatnonzero(valid)
        if idx.size:
            raw = np.stack([inputs[f"x{i}"][idx] for i in range(plan.k)], axis=1)
            vd[idx] = np.asarray(evaluate(plan, raw, divider=extra["divider"])["vd"],
                                 dtype=np.int64)
        return {p: np.ascontiguousarray(vd[:, o]) for o, p in enumerate(ports)}, None
    extra = dict(cfg.extra)
    if cfg.channels > 1:
        # C controllers on one core: in_ch, ysp, y -> out_ch, r (golden.fuzzypi.run_channels),
        # each channel on its own plan
        state = fuzzypi.ChannelsState.reset(cfg.channels) if state is None else state
        out = fuzzypi.run_channels(cfg.plans, inputs["in_ch"], inputs["ysp"], inputs["y"],
                                   valid, state=state, **extra)
        return {"out_ch": out["ch"], "r": out["r"]}, state
    state = fuzzypi.FuzzyPIState() if state is None else state
    out = fuzzypi.run(cfg.plans[0], inputs["ysp"], inputs["y"], valid, state=state, **extra)
    return {"r": out["r"]}, state
