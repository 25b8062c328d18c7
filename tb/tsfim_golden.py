"""What the TS-FIM bench compares against: the system, its plan and the golden segment model.

The bench reads the system on its own, from what the design was generated from: the paper's
controller at the N and T of ``TB_N``/``TB_T`` when ``TB_SPEC`` is empty, else the file
``TB_SPEC`` names (a v1 or v2 TOML spec, a MATLAB ``.fis`` or a fuzzylite ``.fll`` file,
imported with its breakpoints rounded to the hardware's grid as ``--fis``/``--fll`` do), a v1
controller through ``golden.spec.load_spec``. Its canonical TOML must equal
the ``spec_toml`` of the generator's meta data, so the golden model and the hardware describe
the same system. The output ports are named by docs/numerics.md §8 (``vd`` for one output,
``vd_<name>`` per output), independently of the generator, and must be exactly the meta's
output ports.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

__all__ = ["IMPORTED", "load_system", "make_plan", "output_ports", "divider_of", "check_meta",
           "segment_model"]

#: File suffixes read through the importers (``golden.general.importers``), by format.
IMPORTED = {".fis": "fis", ".fll": "fll"}


def load_system(spec_path, *, n=None, t=None):
    """The :class:`golden.general.system.FuzzySystem` the bench checks.

    Parameters
    ----------
    spec_path : str or pathlib.Path or None
        Empty or None: the paper's controller; a ``.fis``/``.fll`` file: imported
        (``golden.general.importers.load_imported``, ``snap=True``); any other file: a v1 or v2
        TOML spec (``golden.general.convert.load_controller``, a v1 controller in its general form).
    n, t : int, optional
        Resolutions; None keeps the file's (the paper's controller: its defaults).
    """
    from golden.general.convert import load_controller
    from golden.general.importers import load_imported
    from golden.spec import SpecWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        if spec_path and Path(spec_path).suffix.lower() in IMPORTED:
            return load_imported(spec_path, IMPORTED[Path(spec_path).suffix.lower()], n=n, t=t,
                                 snap=True)
        # the paper's controller (empty), a v1 or v2 TOML file: the one loader
        return load_controller(spec_path or None, n=n, t=t).system


def make_plan(system):
    """``make_general_plan(system)``; the plan's rounding warnings are the spec's business.

    Parameters
    ----------
    system : golden.general.system.FuzzySystem
    """
    from golden.general.plan import make_general_plan
    from golden.spec import SpecWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        return make_general_plan(system)


def output_ports(system) -> list:
    """Port names of the outputs, in output order (docs/numerics.md §8).

    Parameters
    ----------
    system : golden.general.system.FuzzySystem
    """
    if len(system.outputs) == 1:
        return ["vd"]
    return [f"vd_{o.name}" for o in system.outputs]


def divider_of(meta) -> str:
    """The divider the design was generated with (``fixed`` unless the meta says
    ``binary32``; a wtsum system states none).

    Parameters
    ----------
    meta : dict
        The generator's meta data.
    """
    return meta["general"].get("divider") or "fixed"


def check_meta(system, meta) -> None:
    """Fail unless the meta data describes this system: same canonical TOML, same ports
    (``in_valid``, ``x0..x{k-1}`` signed N + 1 in, ``out_valid``, the output ports signed N + 1).

    Parameters
    ----------
    system : golden.general.system.FuzzySystem
    meta : dict
        The generator's meta data.
    """
    from golden.general.spec_toml import to_toml

    toml = meta.get("spec_toml")
    assert toml and toml[0] == to_toml(system), \
        "the design was generated from another system than the bench's spec"
    width = system.n + 1
    want = {"clk": ("in", 1), "rst": ("in", 1), "in_valid": ("in", 1), "out_valid": ("out", 1)}
    want.update({f"x{i}": ("in", width) for i in range(system.k)})
    want.update({p: ("out", width) for p in output_ports(system)})
    if "tunable" in meta:
        # a retunable core (docs/tunable.md): its AXI4-Lite slave, left idle by the benches
        from hdl_gen.regbank import AXIL_PORTS

        aw = int(meta["regmap"]["addr_width"])
        want.update({p: (d, aw if w == "addr" else w) for p, d, w in AXIL_PORTS})
    got = {p["name"]: (p["direction"], int(p["width"])) for p in meta["ports"]}
    assert got == want, f"ports {got} differ from docs/general.md §5: {want}"
    for p in meta["ports"]:
        if p["name"] in want and want[p["name"]][1] > 1 and p.get("format") != "axi4-lite":
            assert p["signed"], f"port {p['name']} must be signed"


def segment_model(plan, ports, divider="fixed"):
    """Golden model of a reset-free segment (:func:`tb.harness.expected_outputs`): every output
    ``golden.general.model.evaluate`` (with ``divider``) of the valid samples, 0 on idle
    cycles.

    Parameters
    ----------
    plan : golden.general.plan.GeneralPlan
    ports : list of str
        Output port names in output order (:func:`output_ports`).
    divider : str
        The quotient, ``"fixed"`` (default) or ``"binary32"``.
    """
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
