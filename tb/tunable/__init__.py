"""The bench of a retunable core (``--tunable consequents`` or ``all``, docs/tunable.md).

:func:`variant` makes a controller B of the structure of A (other consequents and weights);
:func:`image` is the list of AXI4-Lite writes that loads B's fields into a core generated
from A, the commit last; :func:`make_case` writes what the cocotb module
(:mod:`tb.tunable.cocotb_tunable`) needs: the stimulus, the golden outputs of A and of B for
every sample (``golden.general.model.evaluate`` in the core's formats), and the image.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np

__all__ = ["variant", "image", "make_case", "controller_outputs", "smooth_system"]

#: Per smooth kind, the indices of its location parameters (moved by one shift) and of its
#: width parameters (scaled by one factor), MATLAB's orders (golden.general.smooth)
_SMOOTH_MOVES = {"gauss": ((1,), (0,)), "gauss2": ((1, 3), (0, 2)), "gbell": ((2,), (0,)),
                 "sig": ((1,), (0,)), "dsig": ((1, 3), (0, 2)), "psig": ((1, 3), (0, 2)),
                 "z": ((0, 1), ()), "s": ((0, 1), ()), "pi": ((0, 1, 2, 3), ())}


def smooth_system(active: bool = False):
    """A two-input system with smooth MFs (tables) beside piecewise ones, the full 3 × 3
    grid of linear rules (min, wtaver), N = 8, T = 4: the smooth case of ``--tunable all``.
    ``active``: z, pi, s and z, tri, s MFs, at most two adjacent ones non-zero at every raw
    input (the active-rule precondition holds); else gauss, gbell, sig and z, tri, psig."""
    from golden.general.system import MF, FuzzySystem, Input, Output, Rule

    if active:
        x = Input("x", -1.0, 1.0, (MF("n", "z", (-0.6, -0.1)), MF("m", "pi", (-0.6, -0.1, 0.1, 0.6)),
                                   MF("p", "s", (0.1, 0.6))))
        y = Input("y", 0.0, 4.0, (MF("lo", "z", (0.5, 1.75)), MF("mid", "tri", (1.0, 2.0, 3.0)),
                                  MF("hi", "s", (2.25, 3.5))))
    else:
        x = Input("x", -1.0, 1.0, (MF("n", "gauss", (0.3, -0.5)), MF("m", "gbell", (0.3, 2.0, 0.1)),
                                   MF("p", "sig", (9.0, 0.5))))
        y = Input("y", 0.0, 4.0, (MF("lo", "z", (0.5, 2.0)), MF("mid", "tri", (1.0, 2.0, 3.0)),
                                  MF("hi", "psig", (4.0, 2.5, -6.0, 3.8))))
    rules = tuple(Rule((i, j), ((0.25 * (i - 1), 0.125 * (j - 1), 0.25 * (i + j) - 0.5),))
                  for i in range(3) for j in range(3))
    return FuzzySystem(n=8, t=4, inputs=(x, y), outputs=(Output("u", -1.0, 1.0),), rules=rules,
                       name="smooth_2in" + ("_active" if active else ""))


def _moved_smooth(system, inp, mf, rng, shift=None):
    """``mf`` (a smooth MF of ``inp``) moved: its location parameters by one shift of up to
    4 % of the input's range (``shift``: that fraction, given), its widths scaled by one
    factor in [0.85, 1.15] (not with a given shift), so that its table keeps the core's size
    b (the structure; tried with smaller moves, else the MF unchanged)."""
    from golden.general.scaling import input_scale
    from golden.general.smooth import table_plan
    from golden.plan import MU_GUARD_BITS

    sc = input_scale(inp, system.n)
    m = system.n + MU_GUARD_BITS
    b = table_plan(mf, sc, n=system.n, m=m).b
    locs, widths = _SMOOTH_MOVES[mf.kind]
    frac = float(rng.uniform(-0.04, 0.04)) if shift is None else shift
    factor = 1.0 if shift is not None else float(rng.uniform(0.85, 1.15))
    for _ in range(8):
        p = list(mf.params)
        for q in locs:
            p[q] += frac * (inp.hi - inp.lo)
        for q in widths:
            p[q] *= factor
        new = dataclasses.replace(mf, params=tuple(p))
        if new.params != mf.params and table_plan(new, sc, n=system.n, m=m).b == b:
            return new
        frac, factor = frac / 2, 1.0 + (factor - 1.0) / 2
    return mf


def moved_mfs(system, rng, ordered: bool = False):
    """The inputs of ``system`` with every piecewise MF's breakpoints moved on the 2^-T grid
    (after the input's scaling): the MF shifted by up to 3 steps and each distinct point by
    up to 2 more, distinct points kept distinct and in order, equal ones (vertical edges)
    equal, every point inside the breakpoint format (|P| < 2^(2T)): a controller of the
    structure that ``--tunable all`` keeps; every smooth MF moved and widened or narrowed
    (its table's samples change, its size b stays: :func:`_moved_smooth`). ``ordered``: one increasing map of all the
    breakpoints of each input instead (the order of every pair of points of the input, so
    which MFs overlap where, is kept: the active-rule precondition still holds)."""
    from golden.general.scaling import input_scale

    t = system.t
    lim = (1 << (2 * t)) - 1
    inputs = []
    for inp in system.inputs:
        sc = input_scale(inp, system.n)
        mfs = []
        shared = None
        # the smooth MFs of the input: one common shift (ordered: keeps which MFs overlap)
        smooth_shift = float(rng.uniform(-0.02, 0.02)) if ordered and not all(
            mf.piecewise for mf in inp.mfs) else None
        if ordered:
            every = sorted({int(sc.units(p, t)) for mf in inp.mfs if mf.piecewise
                            for p in mf.params})
            shared = _increasing(every, rng, lim)
        for mf in inp.mfs:
            if not mf.piecewise:
                # a smooth MF: moved, its table's size b kept
                mfs.append(_moved_smooth(system, inp, mf, rng, smooth_shift))
                continue
            units = [int(sc.units(p, t)) for p in mf.params]
            if shared is not None:
                params = tuple(sc.center + sc.scale * shared[u] / (1 << t) for u in units)
                mfs.append(dataclasses.replace(mf, params=params))
                continue
            new = _increasing(sorted(set(units)), rng, lim)
            params = tuple(sc.center + sc.scale * new[u] / (1 << t) for u in units)
            mfs.append(dataclasses.replace(mf, params=params))
        inputs.append(dataclasses.replace(inp, mfs=tuple(mfs)))
    return tuple(inputs)


def _increasing(distinct, rng, lim) -> dict:
    """A strictly increasing map of the increasing integers ``distinct`` into [-lim, lim]:
    one shift of up to 3 and a move of up to 2 more each."""
    if not distinct:        # no piecewise MF on this input
        return {}
    shift = int(rng.integers(-3, 4))
    new, prev = {}, None
    for u in distinct:
        v = min(max(u + shift + int(rng.integers(-2, 3)), -lim), lim)
        if prev is not None and v <= prev:
            v = prev + 1
        new[u] = prev = v
    if prev > lim:          # pushed past the top: slide the MF down
        new = {u: v - (prev - lim) for u, v in new.items()}
    return new


def variant(system, seed: int, mfs: bool = False, ordered: bool = False,
            limits: bool = True):
    """A controller of ``system``'s structure (its ports' scales too): in the output's units
    per input unit (docs/numerics.md §4) every coefficient drawn in [-0.4, 0.4] and every
    constant in [-0.5, 0.5], on a 2^-6 grid; every weight in (0, 1] on a 2^-8 grid; with
    ``mfs`` (for ``--tunable all``) the breakpoints moved too (:func:`moved_mfs`, ``ordered``
    its order-keeping map, for the active-rule core), and a Fuzzy-PI's kp, ki (each
    ``[[fuzzypi.channels]]`` entry's) and, with ``limits`` (a one-channel core), vmin, vmax
    scaled."""
    from golden.general.scaling import input_scale, output_scales

    rng = np.random.default_rng(seed)
    ins = [input_scale(inp, system.n) for inp in system.inputs]
    outs = output_scales(system)
    rules = []
    for r in system.rules:
        cons = []
        for o, c in enumerate(r.consequents):
            if c is None:
                cons.append(None)
                continue
            sy, cy = outs[o].scale, outs[o].center
            a = [float(np.round(rng.uniform(-0.4, 0.4) * 64) / 64) * sy / sc.scale
                 for sc in ins]
            u = float(np.round(rng.uniform(-0.5, 0.5) * 64) / 64)
            const = (cy if system.defuzz == "wtaver" else 0.0) + u * sy \
                - sum(ai * sc.center for ai, sc in zip(a, ins))
            cons.append(tuple(a) + (const,))
        rules.append(dataclasses.replace(r, consequents=tuple(cons),
                                         weight=float(rng.integers(1, 257)) / 256))
    if mfs:
        pi = system.fuzzypi
        if pi:
            # a Fuzzy-PI's own kp, ki, vmin, vmax (fields of a --tunable all core): the gains
            # scaled by 1/2 .. 3/2 (per channel entry too), each limit by 1/2 .. 1 (the fields
            # hold twice); a channel core keeps its limits
            from golden.general.spec_toml import pi_channels

            # (a draw of its own: the MFs' below stay those of the seed)
            pr = np.random.default_rng(seed + 7919)
            f = pr.uniform(0.5, 1.5, size=2)
            g = pr.uniform(0.5, 1.0, size=2)
            pi = dict(pi, kp=pi["kp"] * f[0], ki=pi["ki"] * f[1])
            if limits and "channels" not in pi:
                pi.update(vmin=pi["vmin"] * g[0], vmax=pi["vmax"] * g[1])
            if "channels" in pi:
                entries = []
                for own, full in zip(pi["channels"], pi_channels(system.fuzzypi)):
                    h = pr.uniform(0.5, 1.5, size=2)
                    entries.append(dict(own, kp=full["kp"] * h[0], ki=full["ki"] * h[1]))
                pi["channels"] = tuple(entries)
        return dataclasses.replace(system, rules=tuple(rules), fuzzypi=pi,
                                   inputs=moved_mfs(system, rng, ordered))
    return dataclasses.replace(system, rules=tuple(rules))


def image(meta: dict, plan) -> list:
    """B's image: :func:`hdl_gen.tunable.image` (every word of the map, the commit last)."""
    from hdl_gen.tunable import image as core_image

    return core_image(meta, plan)


def make_case(meta: dict, system_a, system_b, *, samples: int, seed: int) -> dict:
    """What the cocotb bench reads (JSON-able): ``x`` (samples × k raw inputs), ``a`` and
    ``b`` (samples × outputs, the golden outputs of A and of B), ``writes`` (B's image),
    ``ports`` (input and output port names)."""
    from golden.general.model import evaluate
    from golden.general.tunable import core_formats, core_plan

    fm = core_formats(meta)
    divider = meta["parameters"].get("divider") or "fixed"
    plan_a, plan_b = core_plan(meta, system_a), core_plan(meta, system_b)
    rng = np.random.default_rng(seed)
    if meta["design"] == "fuzzypi":
        return _controller_case(meta, system_a, system_b, plan_a, plan_b, rng, samples)
    x = rng.integers(-(1 << fm.n), 1 << fm.n, size=(samples, system_a.k))
    ga = evaluate(plan_a, x, divider=divider)["vd"]
    gb = evaluate(plan_b, x, divider=divider)["vd"]
    # the outputs: the flat top's vd ports, or the fields of an AXI4-Stream top's m_axis_tdata
    outs = [f["name"] for f in meta["axis"]["m_axis_tdata"]] if "axis" in meta else \
        [p["name"] for p in meta["ports"] if p["direction"] == "out" and p["name"].startswith("vd")]
    writes = image(meta, plan_b)
    # the first word read back: its field bits, sign-extended for a signed field's top word
    reg = next(r for r in meta["regmap"]["registers"] if r["addr"] == writes[0][0])
    back = writes[0][1] & ((1 << reg["bits"]) - 1)
    if reg["signed"] and reg["bits"] < 32 and back >> (reg["bits"] - 1):
        back |= 0xFFFFFFFF & ~((1 << reg["bits"]) - 1)
    return {"x": x.tolist(), "a": ga.tolist(), "b": gb.tolist(), "readback": back,
            "writes": image(meta, plan_b), "writes_a": image(meta, plan_a),
            "inputs": [f"x{i}" for i in range(system_a.k)],
            "outputs": outs, "latency": meta["latency"], "axis": meta.get("axis"),
            "differ": int(np.count_nonzero((ga != gb).any(axis=1)))}


def _controller_case(meta, system_a, system_b, plan_a, plan_b, rng, samples) -> dict:
    """:func:`make_case` of a retunable Fuzzy-PI: the controller has a state (E_prev, R_prev),
    so its outputs depend on where the switch falls; the bench computes them once it knows
    (:func:`controller_outputs` of the case, the count of samples taken before the switch)."""
    from golden.general.spec_toml import to_toml

    from golden.general.plan import make_system_plan

    channels = int(meta.get("channels", 1))
    ipm_a = make_system_plan(system_a).ipm
    y_fmt = ipm_a.y
    ysp = rng.integers(y_fmt.min_int, y_fmt.max_int + 1, size=samples)
    y = rng.integers(y_fmt.min_int, y_fmt.max_int + 1, size=samples)
    # one channel: in every 40 samples the last 30 small errors that change slowly (E a walk
    # that returns towards 0, e_k = 0.8 e_(k-1) + u, within half the range where Ki·E does not
    # saturate, its steps within a third of that of Kp·ΔE), so that the gains count and R
    # leaves its limits, also for the samples in flight at the switch; the rest (a channel
    # core: all) uniform, where the TS-FIM's parameters show most
    slow = (np.arange(samples) % 40 >= 10) & (channels == 1)
    bound = [g.v_hi if g.v_hi is not None else g.v_max for g in (ipm_a.x0_gain, ipm_a.x1_gain)]
    one = max(1, bound[1] // 2)
    step = max(1, min(bound[0] // 3, one))
    walk, e = [], 0
    for u in rng.integers(-step, step + 1, size=int(slow.sum())):
        e = int(np.clip(round(0.8 * e) + int(u), -one, one))
        walk.append(e)
    y[slow] = rng.integers(y_fmt.min_int // 2, y_fmt.max_int // 2, size=int(slow.sum()))
    ysp[slow] = np.clip(y[slow] + walk, y_fmt.min_int, y_fmt.max_int)
    x = np.stack([ysp, y], axis=1)
    ins, outs = ["ysp", "y"], ["r"]
    if channels > 1:
        # random channels, with runs of one channel (forwarding across the switch too)
        ch = rng.integers(0, channels, size=samples)
        for start in range(0, samples, 97):
            ch[start:start + 5] = ch[start]
        x = np.concatenate([ch[:, None], x], axis=1)
        ins, outs = ["in_ch"] + ins, ["out_ch"] + outs
    case = {"x": x.tolist(), "meta": meta, "spec_a": to_toml(system_a),
            "spec_b": to_toml(system_b), "inputs": ins, "outputs": outs,
            "latency": meta["latency"], "writes": image(meta, plan_b),
            "writes_a": image(meta, plan_a)}
    a, b = controller_outputs(case, samples), controller_outputs(case, 0)
    case["differ"] = int(sum(p != q for p, q in zip(a, b)))
    reg = next(r for r in meta["regmap"]["registers"] if r["addr"] == case["writes"][0][0])
    back = case["writes"][0][1] & ((1 << reg["bits"]) - 1)
    if reg["signed"] and reg["bits"] < 32 and back >> (reg["bits"] - 1):
        back |= 0xFFFFFFFF & ~((1 << reg["bits"]) - 1)
    case["readback"] = back
    return case


def controller_outputs(case: dict, taken_before: int) -> list:
    """The ``[r]`` (a channel core: ``[out_ch, r]``) of every sample of a retunable Fuzzy-PI's
    case when its first ``taken_before`` samples are computed with controller A and the rest
    with B, the controllers' state carried across the switch (``golden.fuzzypi.run`` with the core's TS-FIM
    formats, ``golden.general.tunable.core_plan``). The IPM and the IM are the core's, those
    of A: they are fixed, and the core's TS-FIM keeps A's output scale, which the IM's U
    reads (a B made on its own could have another, from its own consequents); a core with
    PI fields (``--tunable all``, one channel) computes with B's kp, ki, vmin, vmax in its
    formats (``golden.general.tunable.pi_controller``)."""
    from golden import fuzzypi
    from golden.general.plan import make_system_plan
    from golden.general.spec_toml import loads_system
    from golden.general.tunable import core_plan

    from golden.general.plan import make_channel_plans

    meta = case["meta"]
    divider = meta["parameters"].get("divider") or "fixed"
    channels = int(meta.get("channels", 1))
    x = np.asarray(case["x"], dtype=np.int64)
    if channels > 1:
        # C controllers, one state each, all on the core's one TS-FIM
        state = fuzzypi.ChannelsState.reset(channels)
        core = make_channel_plans(loads_system(case["spec_a"]), channels)
    else:
        state = fuzzypi.FuzzyPIState()
        core = make_system_plan(loads_system(case["spec_a"]))
    out = []
    for spec, lo, hi in ((case["spec_a"], 0, taken_before),
                         (case["spec_b"], taken_before, len(x))):
        if hi <= lo:
            continue
        system = loads_system(spec)
        tsfim = core_plan(meta, system)
        pi = meta["tunable"].get("pi")
        if pi is not None:
            # kp, ki (vmin, vmax) are fields too: B's, in the core's formats
            from golden.general.tunable import PIFormats, pi_controller, pi_core_im, pi_values

            pf = PIFormats.from_dict(pi)
            values = pi_values(pf, system)
        if channels > 1:
            plans = [dataclasses.replace(p, tsfim=tsfim) for p in core]
            if pi is not None:
                plans = [pi_controller(p, values, pf, c if pf.sets > 1 else 0)
                         for c, p in enumerate(plans)]
            got = fuzzypi.channel_stream(plans, x[lo:hi].tolist(), channels=channels,
                                         state=state, divider=divider)
            out.extend([int(c), int(r)] for c, r in got)
        else:
            plan = dataclasses.replace(core, tsfim=tsfim)
            if pi is not None:
                plan = pi_controller(dataclasses.replace(plan, im=pi_core_im(core.im)), values)
            r = fuzzypi.run(plan, x[lo:hi, 0], x[lo:hi, 1], state=state, divider=divider)["r"]
            out.extend([int(v)] for v in r)
    return out


def dump(case: dict, path) -> None:
    with open(path, "w") as fh:
        json.dump(case, fh)
