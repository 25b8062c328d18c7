"""What a general bench compares against: the system, its plan and the golden segment model.

The system is read from the spec file the design was generated from (``TB_SPEC``) at the N and T
the design states; its canonical TOML must equal the ``spec_toml`` of the generator's meta data,
so the golden model and the hardware describe the same system. The output ports are named by
docs/numerics.md §8 (``vd`` for one output, ``vd_<name>`` per output), independently of the
generator, and must be exactly the meta's output ports.
"""

from __future__ import annotations

import warnings

import numpy as np

__all__ = ["load_system", "make_plan", "output_ports", "divider_of", "check_meta",
           "segment_model"]


def load_system(spec_path, *, n=None, t=None):
    """The FuzzySystem of a v2 spec file (``golden.general.spec_toml.load_system``)."""
    from golden.general.spec_toml import load_system as _load

    return _load(spec_path, n=n, t=t)


def make_plan(system):
    """``make_general_plan(system)``; the plan's rounding warnings are the spec's business."""
    from golden.general.plan import make_general_plan
    from golden.spec import SpecWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        return make_general_plan(system)


def output_ports(system) -> list:
    """Port names of the outputs, in output order (docs/numerics.md §8)."""
    if len(system.outputs) == 1:
        return ["vd"]
    return [f"vd_{o.name}" for o in system.outputs]


def divider_of(meta) -> str:
    """The divider the design was generated with (``fixed`` unless the meta says
    ``binary32``; a wtsum system states none)."""
    return meta["general"].get("divider") or "fixed"


def check_meta(system, meta) -> None:
    """Fail unless the meta data describes this system: same canonical TOML, same ports
    (``in_valid``, ``x0..x{k-1}`` signed N + 1 in, ``out_valid``, the output ports signed N + 1)."""
    from golden.general.spec_toml import to_toml

    toml = meta.get("spec_toml")
    assert toml and toml[0] == to_toml(system), \
        "the design was generated from another system than the bench's spec"
    width = system.n + 1
    want = {"clk": ("in", 1), "rst": ("in", 1), "in_valid": ("in", 1), "out_valid": ("out", 1)}
    want.update({f"x{i}": ("in", width) for i in range(system.k)})
    want.update({p: ("out", width) for p in output_ports(system)})
    got = {p["name"]: (p["direction"], int(p["width"])) for p in meta["ports"]}
    assert got == want, f"ports {got} differ from docs/general.md §5: {want}"
    for p in meta["ports"]:
        if p["name"] in want and want[p["name"]][1] > 1:
            assert p["signed"], f"port {p['name']} must be signed"


def segment_model(plan, ports, divider="fixed"):
    """Golden model of a reset-free segment (:func:`tb.harness.expected_outputs`): every output
    ``golden.general.model.evaluate`` (with ``divider``) of the valid samples, 0 on idle
    cycles."""
    from golden.general.model import evaluate

    k = plan.k

    def model(seg):
        valid = np.asarray(seg["in_valid"], dtype=np.int64)
        raw = np.stack([np.asarray(seg[f"x{i}"], dtype=np.int64) for i in range(k)], axis=1)
        vd = np.asarray(evaluate(plan, raw, divider=divider)["vd"],
                        dtype=np.int64).reshape(len(valid), -1)
        out = {"out_valid": valid}
        for o, name in enumerate(ports):
            out[name] = np.where(valid == 1, vd[:, o], 0)
        return out

    return model
