"""The golden model of the generator options given to ``python -m tb.bulk``.

The bulk harness takes every generator option (:mod:`hdl_gen.options`). Each one reaches the
golden model or is shown not to change the function:

- ``n``, ``t``, ``spec`` make the controller spec (``golden.spec.paper_controller`` or
  ``load_spec``; for ``fuzzypi3`` the per-joint torque limits of ``golden.setpoints``), whose
  plan (``golden.plan.make_plan``) the golden model evaluates;
- ``design`` chooses the golden function (``golden.tsfim.evaluate``, ``golden.fuzzypi.run`` or
  ``run3``); ``arch`` and ``stages`` only place registers, and the harness takes the latency
  from the generator's meta data;
- any other option is passed by name to that golden function when its signature has a keyword
  of that name; otherwise :class:`UnknownOption` is raised: the comparison would be a guess.

The spec built here is checked against the one the generator wrote into its meta data
(``spec_toml``), so the two sides cannot silently model different controllers.
"""

from __future__ import annotations

import dataclasses
import inspect

import numpy as np

__all__ = ["SPEC_OPTIONS", "PLACEMENT_OPTIONS", "UnknownOption", "GoldenConfig",
           "golden_config", "respond"]

#: Options that make the spec the golden model evaluates.
SPEC_OPTIONS = ("n", "t", "spec")
#: Options that only place registers (the latency comes from the meta data).
PLACEMENT_OPTIONS = ("design", "arch", "stages")


class UnknownOption(ValueError):
    """A generator option the golden model does not know."""


def _golden_function(design: str):
    from golden import fuzzypi, tsfim

    return {"tsfimm": tsfim.evaluate, "fuzzypi": fuzzypi.run, "fuzzypi3": fuzzypi.run3}[design]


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
        return self.design != "tsfimm"


def _specs(design: str, kwargs: dict) -> tuple:
    from golden.spec import load_spec, paper_controller

    n, t, spec = kwargs.get("n"), kwargs.get("t"), kwargs.get("spec")
    if spec is None:
        base = paper_controller(n=n, t=t) if n is not None and t is not None else None
        if base is None:
            raise UnknownOption("--n and --t are needed for the paper's controller "
                                "(or give --spec FILE)")
    else:
        base = load_spec(spec, n=n, t=t)
    if design != "fuzzypi3":
        return (base,)
    from golden.setpoints import TORQUE_LIMITS_NM

    return tuple(base.replace(vmin=lo, vmax=hi) for lo, hi in TORQUE_LIMITS_NM)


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
    from golden.plan import make_plan

    design = kwargs["design"]
    if design not in ("tsfimm", "fuzzypi", "fuzzypi3"):
        raise UnknownOption(f"design must be tsfimm, fuzzypi or fuzzypi3 for the bulk "
                            f"harness, not {design!r}")
    func = _golden_function(design)
    accepted = inspect.signature(func).parameters
    extra = []
    for key, value in sorted(kwargs.items()):
        if key in SPEC_OPTIONS or key in PLACEMENT_OPTIONS:
            continue
        if key in accepted and key not in ("plan", "plans"):
            extra.append((key, value))
            continue
        raise UnknownOption(
            f"generator option {key!r} (= {value!r}) is not known to the golden model "
            f"({func.__module__}.{func.__name__} has no keyword {key!r}); tb.bulk will not "
            "guess what it changes: leave it out, or give the golden model that option first")
    specs = _specs(design, kwargs)
    toml = meta.get("spec_toml")
    if toml is not None and list(toml) != [s.to_toml() for s in specs]:
        raise UnknownOption("the generator's spec (meta spec_toml) differs from the spec the "
                            "golden side built from the same options; refusing to compare")
    plans = tuple(make_plan(s) for s in specs)
    return GoldenConfig(design=design, plans=plans, extra=tuple(extra))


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
    from golden import fuzzypi, tsfim

    extra = dict(cfg.extra)
    if cfg.design == "tsfimm":
        vd = np.zeros(valid.shape, dtype=np.int64)
        idx = np.flatnonzero(valid)
        if idx.size:
            vd[idx] = tsfim.evaluate(cfg.plans[0].tsfim, inputs["x0"][idx], inputs["x1"][idx],
                                     **extra)
        return {"vd": vd}, None
    if cfg.design == "fuzzypi":
        state = fuzzypi.FuzzyPIState() if state is None else state
        out = fuzzypi.run(cfg.plans[0], inputs["ysp"], inputs["y"], valid, state=state, **extra)
        return {"r": out["r"]}, state
    states = [fuzzypi.FuzzyPIState() for _ in range(3)] if state is None else state
    ysp = np.stack([inputs[f"ysp{j}"] for j in range(3)], axis=1)
    y = np.stack([inputs[f"y{j}"] for j in range(3)], axis=1)
    out = fuzzypi.run3(cfg.plans, ysp, y, valid, states=states, **extra)
    return {f"r{j}": np.ascontiguousarray(out["r"][:, j]) for j in range(3)}, states
