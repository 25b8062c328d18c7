"""What the JSON sidecar of a general design (spec v2) says about its ports.

A general TS-FIM (:class:`hdl_gen.general.GeneralTSFIM`) computes on raw integers; the physical
values map to them by the scaling of ``docs/numerics.md`` §1 (:mod:`golden.general.scaling`).
:func:`general_meta` writes, per port, that scale (centre, scale, declared range) and what to
feed or read, with N, T, M, cf, the latency and the kinds of the membership functions (and
the table size of a smooth one); :func:`general_summary` is the one-line plan summary of the
header.
"""

from __future__ import annotations

__all__ = ["general_meta", "general_summary"]


def _num(v):
    """A float that is an integer is written as one (deterministic JSON either way)."""
    v = float(v)
    return int(v) if v.is_integer() and abs(v) < 2 ** 53 else v


def _table_meta(table) -> dict:
    """Size and bound of a smooth MF's table (:class:`golden.general.smooth.TablePlan`)."""
    out = {}
    for key, names in (("table_bits", ("b", "bits")), ("bound", ("bound",))):
        for name in names:
            if hasattr(table, name):
                out[key] = _num(getattr(table, name))
                break
    if "table_bits" in out:
        out["table_size"] = (1 << int(out["table_bits"])) + 1
    return out


def general_meta(system, plan, top) -> dict:
    """The ``general`` entry of the meta of ``top`` (a GeneralTSFIM of ``plan``, ``system``)."""
    from golden.general.scaling import input_scale, output_scales

    view = top.view
    n = view.n
    inputs = []
    for i, inp in enumerate(system.inputs):
        sc = input_scale(inp, n)
        mfs = []
        for mf, hw in zip(inp.mfs, view.mfs[i]):
            entry = {"name": mf.name, "kind": mf.kind, "params": [_num(p) for p in mf.params]}
            if hw.kind == "table":
                entry.update(_table_meta(hw.table))
            mfs.append(entry)
        inputs.append({
            "port": f"x{i}", "name": inp.name, "range": [_num(inp.lo), _num(inp.hi)],
            "center": _num(sc.center), "scale": _num(sc.scale),
            "feed": f"x{i} = sat(rhu((x - center) / scale * 2^{n}), -2^{n}, 2^{n} - 1), "
                    f"x clamped to range first",
            "mfs": mfs})
    outputs = []
    for o, (out, sc, port) in enumerate(zip(system.outputs, output_scales(system),
                                            top.output_ports)):
        hw = view.outputs[o]
        outputs.append({
            "port": port, "name": out.name, "range": [_num(out.lo), _num(out.hi)],
            "center": _num(sc.center), "scale": _num(sc.scale),
            "covers": [_num(sc.center - sc.scale),
                       _num(sc.center + sc.scale * (1 - 2.0 ** -n))],
            "read": f"y = center + scale * {port} * 2^-{n} (signed), valid with out_valid",
            "mid": hw.mid, "zf": hw.zf,
            "rules": [c.rule for c in hw.consequents]})
    so = {"so": view.so} if view.so != view.m else {}    # docs/numerics.md §3
    return {"n": n, "t": view.t, "m": view.m, **so, "cf": view.cf, "k": view.k,
            "tnorm": system.tnorm, "defuzz": system.defuzz,
            "divider": top.divider if system.defuzz == "wtaver" else None,
            "latency": top.latency, "multipliers": top.multipliers,
            "rules": len(system.rules), "inputs": inputs, "outputs": outputs}


def general_summary(plan, top) -> dict:
    """The header's plan line: N, T, M, cf, zf per output, multipliers."""
    view = top.view
    return {"N": view.n, "T": view.t, "M": view.m, "cf": view.cf, "k": view.k,
            "rules": len(view.rules), "outputs": len(view.outputs),
            "zf": [o.zf for o in view.outputs], "multipliers": top.multipliers}
