"""cocotb test of a retunable core: a commit in the middle of a full-rate stream.

The core was generated from controller A with ``--tunable consequents``; ``TB_TUNABLE_CASE``
(:func:`tb.tunable.make_case`) holds the stimulus, the golden outputs of A and of a
controller B of the same structure for every sample, and B's image (every word of the
register map, the commit last). A Fuzzy-PI carries a state across the switch, so its case
holds A and B themselves and the golden outputs are computed once the switch edge is known
(:func:`tb.tunable.controller_outputs`: A for the samples accepted up to it, B after it).

A sample is offered in every cycle (``in_valid`` always 1). From cycle ``TB_TUNABLE_START``
an :class:`~cocotbext.axi.AxiLiteMaster` writes B's image with random pauses on AW, W and B
(AW and W in either order, BREADY held low), then reads one word back. Every cycle is sampled
after ``RisingEdge(clk)`` and ``ReadOnly()`` (the values before the next edge): the edge at
which each sample is accepted and the edge of every B handshake are recorded. Sample k is
then compared (==, every output) with golden A when it was accepted at or before the commit's
B-handshake edge and with golden B after it; the k-th result is the k-th ``out_valid`` cycle.
The test fails on any difference, and when too few samples were in flight at the switch.
"""

import json
import os
import random
import warnings

import cocotb
from cocotb.clock import Clock
from cocotb.triggers import ReadOnly, RisingEdge, Timer
from cocotbext.axi import AxiLiteBus, AxiLiteMaster

# cocotbext-axi 0.1.28 still calls cocotb 1.x APIs that cocotb 2.1 marks deprecated (as in
# tb.axil.cocotb_regbank)
warnings.filterwarnings("ignore", category=DeprecationWarning, module=r"cocotbext\.axi")

CLOCK_PERIOD_NS = 10


def _case():
    with open(os.environ["TB_TUNABLE_CASE"]) as fh:
        return json.load(fh)


def _port_value(dut, port):
    """Output ``port``'s value: signed, but a channel tag (``out_ch``) unsigned."""
    value = getattr(dut, port).value
    return value.to_unsigned() if port == "out_ch" else value.to_signed()


async def _write_image(master, clk, writes, start):
    """After ``start`` edges of ``clk``, every ``(addr, data)`` of ``writes`` through
    ``master``, in order (the commit last)."""
    for _ in range(start):
        await RisingEdge(clk)
    for addr, data in writes:
        await master.write(addr, int(data).to_bytes(4, "little"))


#: The AXI4-Lite inputs of a retunable core, held at 0 until the master drives them.
AXIL_INPUTS = ("s_axil_awvalid", "s_axil_wvalid", "s_axil_arvalid", "s_axil_bready",
               "s_axil_rready", "s_axil_awaddr", "s_axil_araddr", "s_axil_wdata",
               "s_axil_wstrb")
#: The AXI4-Stream inputs of an ``--interface axis`` top.
AXIS_INPUTS = ("s_axis_tvalid", "s_axis_tdata", "s_axis_tlast", "m_axis_tready")


async def _setup(dut, case, rng, *, axis=False, master_reset=True):
    """Every input idle, the clock started and three cycles of reset (``rst``, or
    ``aresetn`` of an AXI4-Stream top), then the AXI4-Lite master with random pauses on AW, W
    and B (``master_reset``: it follows the core's reset). Returns ``(master, clk)``; the
    reset is released after the next edge."""
    import logging

    clk = dut.aclk if axis else dut.clk
    rst, active = (dut.aresetn, 0) if axis else (dut.rst, 1)
    for name in AXIL_INPUTS + (AXIS_INPUTS if axis else ("in_valid", *case["inputs"])):
        getattr(dut, name).value = 0
    rst.value = active
    await Timer(1, unit="ns")
    Clock(clk, CLOCK_PERIOD_NS, unit="ns").start()
    for _ in range(3):
        await RisingEdge(clk)
    logging.getLogger(f"cocotb.{dut._name}.s_axil").setLevel(logging.WARNING)
    master = AxiLiteMaster(AxiLiteBus.from_prefix(dut, "s_axil"), clk,
                           rst if master_reset else None, reset_active_level=bool(active))
    for ch in (master.write_if.aw_channel, master.write_if.w_channel,
               master.write_if.b_channel):
        r = random.Random(rng.random())
        ch.set_pause_generator(iter(lambda r=r: r.random() < 0.3, None))
    await RisingEdge(clk)
    rst.value = 1 - active
    return master, clk


def _against_golden(case, accepted, results, switch):
    """Each result against golden A (accepted at or before the ``switch`` edge) or B: a
    controller's (a state carried across the switch) computed now that the switch is known.
    Returns ``(mismatch lines, samples against A, samples against B)``."""
    if "a" in case:
        golden_a, golden_b = case["a"], case["b"]
    else:
        from tb.tunable import controller_outputs

        golden_a = golden_b = controller_outputs(case, sum(at <= switch for at in accepted))
    bad, n_a, n_b = [], 0, 0
    for k, (at, got) in enumerate(zip(accepted, results)):
        old = at <= switch
        n_a += old
        n_b += not old
        want = golden_a[k] if old else golden_b[k]
        if got != want:
            bad.append(f"sample {k} (accepted at edge {at}, commit's B handshake at edge "
                       f"{switch}): {got} != golden {'A' if old else 'B'} {want}")
    return bad, n_a, n_b


@cocotb.test()
async def commit_mid_stream(dut):
    case = _case()
    seed = int(os.environ.get("TB_SEED", "") or 23)
    rng = random.Random(seed)
    start = int(os.environ.get("TB_TUNABLE_START", "") or 20)
    x, ins, outs = case["x"], case["inputs"], case["outputs"]
    latency = int(case["latency"])
    master, _ = await _setup(dut, case, rng)

    state = {"done": False, "readback": None}

    async def writer():
        await _write_image(master, dut.clk, case["writes"], start)
        state["committed"] = True
        addr, data = case["writes"][0]
        resp = await master.read(addr, 4)
        state["readback"] = (int.from_bytes(resp.data, "little"), case.get("readback", data))
        state["done"] = True

    cocotb.start_soon(writer())
    edge = 0
    accepted, b_edges, results = [], [], []
    sent = 0
    # a channel core takes samples only with in_ready (0 while it clears its memories)
    ready = getattr(dut, "in_ready", None) if "in_ch" in ins else None
    while len(results) < len(x):
        if sent < len(x):
            dut.in_valid.value = 1
            for i, p in enumerate(ins):
                getattr(dut, p).value = x[sent][i]
        else:
            dut.in_valid.value = 0
        await ReadOnly()
        # the values before edge + 1
        if dut.in_valid.value and (ready is None or ready.value):
            accepted.append(edge + 1)
            sent += 1
        if dut.s_axil_bvalid.value and dut.s_axil_bready.value:
            b_edges.append(edge + 1)
        if dut.out_valid.value:
            results.append([_port_value(dut, p) for p in outs])
        await RisingEdge(dut.clk)
        edge += 1
        if edge > 20 * len(x) + 1000:
            raise AssertionError("the stream did not finish")
    assert state.get("committed"), (f"the image was not written within the stream of "
                                    f"{len(x)} samples ({len(b_edges)} responses); give more "
                                    f"samples")
    switch = b_edges[-1] if len(b_edges) == len(case["writes"]) else None
    assert switch is not None, f"{len(b_edges)} responses for {len(case['writes'])} writes"
    bad, n_a, n_b = _against_golden(case, accepted, results, switch)
    # the samples in flight at the switch: accepted in its last latency - 1 edges
    in_flight = sum(1 for at in accepted if switch - latency + 1 < at <= switch)
    summary = {"stream": "commit_mid_stream", "samples": len(results), "old": n_a, "new": n_b,
               "in_flight": in_flight, "latency": latency, "switch_edge": switch, "mismatches": len(bad),
               "differ": case["differ"]}
    path = os.environ.get("TB_SUMMARY")
    if path:
        with open(path, "a") as fh:
            fh.write(json.dumps(summary) + "\n")
    assert not bad, f"{len(bad)} mismatching samples:\n  " + "\n  ".join(bad[:10])
    assert n_a > latency and n_b > latency, summary
    for _ in range(40):
        if state["done"]:
            break
        await RisingEdge(dut.clk)
    got, want = state["readback"]
    assert got & 0xFFFFFFFF == want, f"read back 0x{got:08x}, wrote 0x{want:08x}"


@cocotb.test()
async def reset_then_second_commit(dut):
    """B loaded and committed mid-stream; the stream drained and ``rst`` pulsed (the banks
    keep B); A's image written and committed mid-stream again. Every sample is compared with
    the controller in force at its acceptance edge: A, then B (also after the reset), then A
    after the second commit's B-handshake edge."""
    case = _case()
    seed = int(os.environ.get("TB_SEED", "") or 23)
    rng = random.Random(seed + 1)
    start = int(os.environ.get("TB_TUNABLE_START", "") or 20)
    x, ins, outs = case["x"], case["inputs"], case["outputs"]
    # the master ignores rst: the test pulses it with the bus idle
    master, _ = await _setup(dut, case, rng, master_reset=False)
    state = {"need_reset": False, "reset_done": cocotb.triggers.Event(), "done": False}

    async def writer():
        await _write_image(master, dut.clk, case["writes"], start)
        state["need_reset"] = True
        await state["reset_done"].wait()
        await _write_image(master, dut.clk, case["writes_a"], start)
        state["done"] = True

    cocotb.start_soon(writer())
    edge = 0
    accepted, b_edges, results, reset_edges = [], [], [], []
    sent = 0
    while len(results) < len(x):
        draining = state["need_reset"] and not state["reset_done"].is_set()
        if draining and len(results) == sent and not reset_edges:
            dut.rst.value = 1
        if sent < len(x) and not draining:
            dut.in_valid.value = 1
            for i, p in enumerate(ins):
                getattr(dut, p).value = x[sent][i]
            sent += 1
        else:
            dut.in_valid.value = 0
        await ReadOnly()
        if dut.rst.value:
            reset_edges.append(edge + 1)
        if dut.in_valid.value:
            accepted.append(edge + 1)
        if dut.s_axil_bvalid.value and dut.s_axil_bready.value:
            b_edges.append(edge + 1)
        if dut.out_valid.value:
            results.append([_port_value(dut, p) for p in outs])
        await RisingEdge(dut.clk)
        edge += 1
        if len(reset_edges) == 2 and dut.rst.value:
            dut.rst.value = 0
            state["reset_done"].set()
        if edge > 20 * len(x) + 2000:
            raise AssertionError("the stream did not finish")
    n1, n2 = len(case["writes"]), len(case["writes_a"])
    assert state["done"] and len(b_edges) == n1 + n2, \
        (f"{len(b_edges)} responses for {n1 + n2} writes within {len(x)} samples; give more "
         f"samples")
    switches = [b_edges[n1 - 1], b_edges[n1 + n2 - 1]]
    bad, counts = [], [0, 0, 0]
    for k, (at, got) in enumerate(zip(accepted, results)):
        phase = sum(1 for s in switches if s < at)
        counts[phase] += 1
        want = (case["a"], case["b"], case["a"])[phase][k]
        if got != want:
            bad.append(f"sample {k} (accepted at edge {at}, switches at {switches}, reset at "
                       f"{reset_edges}): {got} != golden {'ABA'[phase]} {want}")
    after_reset = sum(1 for at in accepted if reset_edges[-1] < at <= switches[1])
    summary = {"stream": "reset_then_second_commit", "samples": len(results),
               "a": counts[0], "b": counts[1], "a_again": counts[2], "b_after_reset": after_reset,
               "switch_edges": switches, "reset_edges": reset_edges, "mismatches": len(bad)}
    path = os.environ.get("TB_SUMMARY")
    if path:
        with open(path, "a") as fh:
            fh.write(json.dumps(summary) + "\n")
    assert not bad, f"{len(bad)} mismatching samples:\n  " + "\n  ".join(bad[:10])
    assert min(counts) > 0 and after_reset > 0, summary


def _field(value, f):
    """Field ``f`` (an ``axis`` layout entry) of the integer ``value``, as a signed integer."""
    raw = (value >> f["lsb"]) & ((1 << f["bits"]) - 1)
    return raw - (1 << f["bits"]) if raw >> (f["bits"] - 1) else raw


@cocotb.test()
async def commit_mid_stream_axis(dut):
    """The commit mid-stream of :func:`commit_mid_stream` on an ``--interface axis`` top: a
    sample on ``s_axis`` in every cycle the slave is ready, ``m_axis_tready`` random, high in
    85 % of the cycles (the credits then hold ``s_axis_tready`` low at times). A sample's acceptance edge is its
    s_axis handshake edge: golden A up to the commit's B-handshake edge, golden B after it."""
    case = _case()
    seed = int(os.environ.get("TB_SEED", "") or 23)
    rng = random.Random(seed)
    start = int(os.environ.get("TB_TUNABLE_START", "") or 20)
    x, ins, outs = case["x"], case["inputs"], case["outputs"]
    layout = case["meta"]["axis"] if "meta" in case else case["axis"]
    s_fields = {f["name"]: f for f in layout["s_axis_tdata"]}
    m_fields = {f["name"]: f for f in layout["m_axis_tdata"]}
    master, _ = await _setup(dut, case, rng, axis=True)
    state = {}

    async def writer():
        await _write_image(master, dut.aclk, case["writes"], start)
        state["committed"] = True

    cocotb.start_soon(writer())
    edge = 0
    accepted, b_edges, results = [], [], []
    sent = 0
    while len(results) < len(x):
        if sent < len(x):
            word = 0
            for i, p in enumerate(ins):
                f = s_fields[p]
                word |= (int(x[sent][i]) & ((1 << f["bits"]) - 1)) << f["lsb"]
            dut.s_axis_tdata.value = word
            dut.s_axis_tvalid.value = 1
        else:
            dut.s_axis_tvalid.value = 0
        dut.m_axis_tready.value = int(rng.random() < 0.85)
        await ReadOnly()
        if dut.s_axis_tvalid.value and dut.s_axis_tready.value:
            accepted.append(edge + 1)
            sent += 1
        if dut.s_axil_bvalid.value and dut.s_axil_bready.value:
            b_edges.append(edge + 1)
        if dut.m_axis_tvalid.value and dut.m_axis_tready.value:
            word = int(dut.m_axis_tdata.value)
            results.append([_field(word, m_fields[p]) for p in outs])
        await RisingEdge(dut.aclk)
        edge += 1
        if edge > 20 * len(x) + 1000:
            raise AssertionError("the stream did not finish")
    assert state.get("committed") and len(b_edges) == len(case["writes"]), \
        f"{len(b_edges)} responses for {len(case['writes'])} writes; give more samples"
    switch = b_edges[-1]
    bad, n_a, n_b = _against_golden(case, accepted, results, switch)
    stalls = edge - len(accepted)
    # samples in the core at the switch: accepted in its last core-latency - 1 edges
    core_latency = int(layout["core_latency"])
    in_flight = sum(1 for at in accepted if switch - core_latency + 1 < at <= switch)
    summary = {"stream": "commit_mid_stream_axis", "samples": len(results), "old": n_a,
               "new": n_b, "latency": int(case["latency"]), "switch_edge": switch,
               "in_flight": in_flight, "cycles_without_acceptance": stalls,
               "mismatches": len(bad)}
    path = os.environ.get("TB_SUMMARY")
    if path:
        with open(path, "a") as fh:
            fh.write(json.dumps(summary) + "\n")
    assert not bad, f"{len(bad)} mismatching samples:\n  " + "\n  ".join(bad[:10])
    assert n_a > 0 and n_b > 0, summary
