"""cocotb tests of an ``--interface axis`` top with cocotbext-axi, against the golden model.

The inputs go in through an :class:`~cocotbext.axi.AxiStreamSource` on ``s_axis``, the results
come out through an :class:`~cocotbext.axi.AxiStreamSink` on ``m_axis``, and an
:class:`~cocotbext.axi.AxiStreamMonitor` on ``s_axis`` records what the core actually accepted.
Pause generators give random ``tvalid`` gaps (source) and random ``tready`` back-pressure
(sink). Every result is compared, in order, with the golden model
(``golden.general.model.evaluate`` with the design's divider, for a TS-FIMM, whose meta data
has a ``general`` entry, of the spec ``TB_SPEC`` or its general form on every output;
``golden.fuzzypi.run`` of the plans a Fuzzy-PI's ``system`` entry states) applied to the
accepted samples; counts sent, accepted and received must be equal and frame boundaries
(``tlast``) must come through unchanged.

A ``--channels C`` top (``fuzzypi --channels C``, ``fuzzypi3``) carries the channel on TID: the
source sends each sample's channel on ``s_axis_tid`` (random orders with back-to-back repeats,
round-robin, and now and then a tag >= C where the TID can hold one), every result's
``m_axis_tid`` is compared with the golden channel, and the expectation is
``golden.fuzzypi.run_channels`` with one plan per channel. A sample with a tag >= C is accepted
and ignored (no result); the bench ends every frame on a present channel, so the frames that
come out are the frames sent without their absent samples, and it counts ``absent``:
accepted = received + absent.

The ``tdata`` layout is read from the generator's meta data (``meta["axis"]``), never assumed.
Configuration: :mod:`tb.config` (``TB_META``, ``TB_DESIGN``, ``TB_N``, ``TB_T``, ``TB_SPEC``,
``TB_SEED``, ``TB_RANDOM`` for the long stream, ``TB_SHORT`` for the others).
"""

import json
import logging
import os
import warnings

import numpy as np

import cocotb
from cocotb.clock import Clock
from cocotb.triggers import ReadOnly, RisingEdge, with_timeout
from cocotb.utils import get_sim_time
from cocotbext.axi import AxiStreamBus, AxiStreamFrame, AxiStreamMonitor, AxiStreamSink, \
    AxiStreamSource

from golden import fuzzypi as golden_fuzzypi
from golden.general.model import evaluate
from tb.config import BenchConfig

__all__ = ["Bench", "golden_outputs", "pack", "unpack"]

# cocotbext-axi 0.1.28 still calls cocotb 1.x APIs (setimmediatevalue) that cocotb 2.1 marks
# deprecated; the benches run with DeprecationWarning as an error, so these calls, and only
# those made from cocotbext.axi, are let through.
warnings.filterwarnings("ignore", category=DeprecationWarning, module=r"cocotbext\.axi")

CLOCK_PERIOD_NS = 10


# --- tdata packing from the meta layout ---------------------------------------------------------

def pack(layout, columns) -> bytes:
    """Beats of ``tdata`` bytes: column ``f["name"]`` sign-extended into its byte field."""
    count = len(columns[layout[0]["name"]])
    out = bytearray()
    for i in range(count):
        for f in layout:
            v = int(columns[f["name"]][i])
            out += (v & ((1 << f["bits"]) - 1)).to_bytes(f["bits"] // 8, "little")
    return bytes(out)


def unpack(layout, data: bytes) -> dict:
    """Inverse of :func:`pack`: name -> int64 array; checks every field is sign-extended."""
    beat = sum(f["bits"] for f in layout) // 8
    assert len(data) % beat == 0, f"{len(data)} bytes is not a whole number of {beat}-byte beats"
    cols = {f["name"]: [] for f in layout}
    for i in range(0, len(data), beat):
        for f in layout:
            lo = i + f["lsb"] // 8
            raw = int.from_bytes(data[lo:lo + f["bits"] // 8], "little", signed=True)
            w = f["width"]
            assert -(1 << (w - 1)) <= raw < (1 << (w - 1)), \
                f"{f['name']} = {raw} is not a {w}-bit value sign-extended to {f['bits']} bits"
            cols[f["name"]].append(raw)
    return {k: np.asarray(v, dtype=np.int64) for k, v in cols.items()}


# --- golden model over the accepted samples -----------------------------------------------------

def golden_outputs(design, plan, cols, *, divider="binary32", ports=None, channels=1) -> dict:
    """Results of the accepted samples ``cols`` (one per beat), from reset (a channel top: of
    the samples whose ``in_ch`` is below ``channels``, with ``out_ch``).

    Parameters
    ----------
    design : str
        ``tsfimm``, ``fuzzypi`` or ``fuzzypi3``.
    plan : GeneralControllerPlan, tuple of GeneralControllerPlan or GeneralPlan
        The width plan (one per channel of a channel top; a general system's GeneralPlan, that
        of every ``tsfimm``, when ``ports`` is given).
    cols : dict
        Input port name -> raw integers.
    divider : str
        The TS-FIM divider the top was generated with (``binary32`` or ``fixed``).
    ports : sequence of str or None
        The output ports of a general system, else None.
    channels : int
        C of a ``--channels C`` top (``cols["in_ch"]`` the tags), 1 otherwise.
    """
    if ports is not None:
        raw = np.stack([np.asarray(cols[f"x{i}"], dtype=np.int64) for i in range(plan.k)],
                       axis=1)
        vd = evaluate(plan, raw, divider=divider)["vd"]
        return {p: vd[:, o] for o, p in enumerate(ports)}
    if channels > 1:
        out = golden_fuzzypi.run_channels(plan, cols["in_ch"], cols["ysp"], cols["y"],
                                          channels=channels, divider=divider)
        taken = out["valid"].astype(bool)
        return {"r": out["r"][taken], "out_ch": out["ch"][taken]}
    return {"r": golden_fuzzypi.run(plan, cols["ysp"], cols["y"], divider=divider)["r"]}


def _general(cfg):
    """(GeneralPlan, output ports, divider) of a TS-FIM design, None otherwise; the system of
    ``TB_SPEC`` (any file :func:`tb.tsfim_golden.load_system` reads, empty for the paper's
    controller) must be the one the design was generated from."""
    if "general" not in cfg.meta:
        return None
    from tb.tsfim_golden import divider_of, load_system, make_plan, output_ports

    from golden.general.spec_toml import to_toml

    # TB_SPEC empty: the paper's controller at TB_N, TB_T (tb.tsfim_golden.load_system)
    system = load_system(cfg.spec_path, n=cfg.n, t=cfg.t)
    assert list(cfg.meta.get("spec_toml", ())) == [to_toml(system)], \
        "the design was generated from another system than the bench's spec"
    return make_plan(system), output_ports(system), divider_of(cfg.meta)


def _plan(cfg):
    """The plans of a Fuzzy-PI top: those the generator states (``meta["system"]``, the v2
    texts of ``spec_toml``), one per channel of a channel top."""
    if "system" not in cfg.meta:
        raise RuntimeError("the meta data of a Fuzzy-PI top must have a 'system' entry")
    plans = cfg.system_plans()
    return plans if int(cfg.meta.get("channels", 1)) > 1 else plans[0]


def _input_ranges(cfg, plan):
    if "general" in cfg.meta:
        return {f"x{i}": plan.x for i in range(plan.k)}
    first = plan[0] if isinstance(plan, tuple) else plan
    return {"ysp": first.ipm.y, "y": first.ipm.y}


# --- pause patterns ---------------------------------------------------------------------------

def random_pauses(rng, p_pause):
    """True (pause) with probability ``p_pause`` on each clock."""
    while True:
        yield bool(rng.random() < p_pause)


def bursty_pauses(rng, longest):
    """Runs of activity and pauses, each 1..``longest`` clocks."""
    while True:
        for value in (False, True):
            for _ in range(int(rng.integers(1, longest + 1))):
                yield value


# --- the bench ------------------------------------------------------------------------------

class Bench:
    """Clock, reset, source, sink and monitor on one ``--interface axis`` top."""

    def __init__(self, dut):
        self.dut = dut
        self.cfg = BenchConfig.from_env()
        self.meta = self.cfg.meta
        ax = self.meta["axis"]
        self.s_layout = ax["s_axis_tdata"]
        self.m_layout = ax["m_axis_tdata"]
        self.latency = int(self.meta["latency"])
        self.depth = int(ax["fifo_depth"])
        assert self.latency == int(ax["core_latency"]) + 1
        general = _general(self.cfg)
        if general is None:
            self.plan, self.ports, self.divider = _plan(self.cfg), None, self.cfg.divider
        else:
            self.plan, self.ports, self.divider = general
            assert [f["name"] for f in self.m_layout] == list(self.ports)
            assert [f["name"] for f in self.s_layout] == [f"x{i}" for i in range(self.plan.k)]
        self.ranges = _input_ranges(self.cfg, self.plan)
        # a channel top: C and the TID's bits (the generator's port list)
        self.channels = int(self.meta.get("channels", 1))
        self.tid = next((int(p["width"]) for p in self.meta["ports"]
                         if p["name"] == "s_axis_tid"), 0)
        assert (self.tid > 0) == (self.channels > 1), (self.tid, self.channels)
        self.beat_bytes = sum(f["bits"] for f in self.s_layout) // 8
        for name in ("cocotb.s_axis", "cocotb.m_axis", "cocotb"):
            logging.getLogger(name).setLevel(logging.WARNING)
        # reset is not connected to the cocotbext-axi models: the bench drives aresetn itself
        # and keeps what the models saw, so that samples lost at a reset can be accounted for
        self.source = AxiStreamSource(AxiStreamBus.from_prefix(dut, "s_axis"), dut.aclk)
        self.sink = AxiStreamSink(AxiStreamBus.from_prefix(dut, "m_axis"), dut.aclk)
        self.accepted = AxiStreamMonitor(AxiStreamBus.from_prefix(dut, "s_axis"), dut.aclk)
        for model in (self.source, self.sink, self.accepted):
            model.log.setLevel(logging.WARNING)

    async def start(self):
        self.dut.aresetn.value = 0
        cocotb.start_soon(Clock(self.dut.aclk, CLOCK_PERIOD_NS, unit="ns").start())
        for _ in range(3):
            await RisingEdge(self.dut.aclk)
        self.dut.aresetn.value = 1
        await RisingEdge(self.dut.aclk)
        # a channel top clears its state memories first (s_axis_tready low meanwhile)
        for _ in range(int(self.meta.get("clear_cycles", 0))):
            await RisingEdge(self.dut.aclk)

    def stimulus(self, rng, count) -> dict:
        """Random samples: half uniform over each input's range, half near 0 (small errors).

        For the Fuzzy-PI designs each sample repeats the previous one with probability 1/2, so
        that runs of a constant error (ED = 0) let the integral path work unsaturated."""
        cols = {}
        for name, q in self.ranges.items():
            full = rng.integers(q.min_int, q.max_int + 1, size=count)
            span = max(1, (q.max_int - q.min_int) // 64)
            small = rng.integers(-span, span + 1, size=count)
            cols[name] = np.where(rng.random(count) < 0.5, full, small).astype(np.int64)
        if self.cfg.design != "tsfimm":
            hold = rng.random(count) < 0.5
            hold[0] = False
            src = np.maximum.accumulate(np.where(hold, 0, np.arange(count)))
            cols = {k: v[src] for k, v in cols.items()}
        if self.tid:
            from tb.fuzzypi.cocotb_channels import channel_stimulus

            q = self.ranges["y"]
            ch = channel_stimulus(rng, count, self.channels, q.min_int, q.max_int)["in_ch"]
            if (1 << self.tid) > self.channels:     # more absent tags than the 1 % there
                absent = rng.random(count) < 0.04
                ch[absent] = rng.integers(self.channels, 1 << self.tid, int(absent.sum()))
            ch[-1] %= self.channels                 # a frame ends on a present channel
            cols["in_ch"] = ch
        return cols

    def present(self, cols) -> np.ndarray:
        """The samples that give a result: all, or those of a channel below C."""
        count = len(next(iter(cols.values())))
        if not self.tid:
            return np.ones(count, dtype=bool)
        return np.asarray(cols["in_ch"]) < self.channels

    def _frame(self, part):
        data = pack(self.s_layout, {k: v for k, v in part.items() if k != "in_ch"})
        if not self.tid:
            return AxiStreamFrame(data)
        return AxiStreamFrame(data, tid=[int(c) for c in part["in_ch"]
                                         for _ in range(self.beat_bytes)])

    def unpack_beats(self, layout, frames, tag) -> dict:
        """The columns of ``frames`` (their ``tdata`` by ``layout``; a channel top's TID per
        beat as column ``tag``)."""
        cols = unpack(layout, b"".join(bytes(f.tdata) for f in frames))
        if self.tid:
            beat = sum(x["bits"] for x in layout) // 8
            ids = []
            for f in frames:
                beats = len(f.tdata) // beat
                t = f.tid
                ids += [int(t)] * beats if isinstance(t, int) else \
                    [int(t[k * beat]) for k in range(beats)]
            cols[tag] = np.asarray(ids, dtype=np.int64)
        return cols

    def frames(self, rng, cols, *, max_beats):
        """Split the samples into frames of 1..``max_beats`` beats (tlast on the last; on a
        channel top the last beat is a present channel, so every frame gives results);
        returns the frames and the results each gives."""
        count = len(next(iter(cols.values())))
        present = self.present(cols)
        assert present[-1] or not self.tid, "the last sample must be of a present channel"
        frames, lengths, i = [], [], 0
        while i < count:
            k = min(count - i, int(rng.integers(1, max_beats + 1)))
            while not present[i + k - 1]:
                k += 1
            part = {n: v[i:i + k] for n, v in cols.items()}
            frames.append(self._frame(part))
            lengths.append(int(present[i:i + k].sum()))
            i += k
        return frames, lengths

    async def collect(self, queue_model, frames_expected, timeout_cycles):
        frames = []
        for _ in range(frames_expected):
            frames.append(await with_timeout(queue_model.recv(), timeout_cycles * CLOCK_PERIOD_NS,
                                             "ns"))
        return frames

    def unpause(self):
        """Stop the pause generators and leave both sides running (a stopped generator leaves
        ``pause`` at its last value)."""
        for model in (self.source, self.sink):
            model.clear_pause_generator()
            model.pause = False

    def record(self, **counts):
        path = os.environ.get("TB_SUMMARY", "")
        if path:
            with open(path, "a") as fh:
                fh.write(json.dumps(counts, sort_keys=True) + "\n")

    def golden(self, cols) -> dict:
        """:func:`golden_outputs` of this design for the accepted samples ``cols``."""
        return golden_outputs(self.cfg.design, self.plan, cols, divider=self.divider,
                              ports=self.ports, channels=self.channels)

    def compare(self, name, accepted_cols, received_cols, *, expected=None):
        """Mismatches of the received results against the golden model of ``accepted_cols``."""
        if expected is None:
            expected = self.golden(accepted_cols)
        n_exp = len(next(iter(expected.values())))
        n_got = len(next(iter(received_cols.values())))
        assert n_got == n_exp, f"{name}: {n_got} results received, {n_exp} expected"
        bad = []
        for k in range(n_exp):
            for port, want in expected.items():
                if int(received_cols[port][k]) != int(want[k]):
                    bad.append(f"result {k}: {port} = {int(received_cols[port][k])}, "
                               f"golden {int(want[k])}")
        return bad

    async def stream(self, name, cols, *, src_pause=None, sink_pause=None, max_beats=16,
                     rng=None):
        """Send ``cols``, receive every result, compare; returns the counts."""
        rng = rng or self.cfg.rng(99)
        self.source.set_pause_generator(src_pause)
        self.sink.set_pause_generator(sink_pause)
        frames, lengths = self.frames(rng, cols, max_beats=max_beats)
        count = len(next(iter(cols.values())))
        absent = count - sum(lengths)
        t0 = get_sim_time("ns")
        for f in frames:
            await self.source.send(f)
        budget = 50 * count + 100 * self.latency + 1000
        got = await self.collect(self.sink, len(frames), budget)
        acc = await self.collect(self.accepted, len(frames), budget)
        cycles = int((get_sim_time("ns") - t0) // CLOCK_PERIOD_NS)
        self.unpause()
        for _ in range(self.latency + 4):
            await RisingEdge(self.dut.aclk)
        extra = self.sink.count() + self.accepted.count()
        acc_cols = self.unpack_beats(self.s_layout, acc, "in_ch")
        got_cols = self.unpack_beats(self.m_layout, got, "out_ch")
        for port, v in cols.items():
            assert np.array_equal(acc_cols[port], v), f"{name}: the core accepted other samples " \
                                                      f"than were sent ({port})"
        bad = self.compare(name, acc_cols, got_cols)
        got_lengths = [len(f.tdata) // (sum(x["bits"] for x in self.m_layout) // 8) for f in got]
        counts = {"stream": name, "sent": count,
                  "accepted": len(next(iter(acc_cols.values()))),
                  "received": len(next(iter(got_cols.values()))), "absent": absent,
                  "mismatches": len(bad), "frames": len(frames),
                  "frames_match": got_lengths == lengths, "extra_beats": extra,
                  "cycles": cycles, "checked_valid": len(next(iter(got_cols.values())))}
        self.record(**counts)
        assert not bad, f"{name}: {len(bad)} mismatches, first: " + "; ".join(bad[:5])
        assert counts["sent"] == counts["accepted"] == counts["received"] + absent, counts
        assert extra == 0, f"{name}: {extra} beats after the stream (duplicates)"
        assert got_lengths == lengths, f"{name}: frame boundaries (tlast) changed"
        self.dut._log.info("%s: %d samples in %d frames over %d cycles, 0 mismatches", name,
                           count, len(frames), cycles)
        return counts


async def _bench(dut):
    bench = Bench(dut)
    dut._log.info("%s: design=%s latency=%d fifo=%d seed=%d", bench.meta["name"],
                  bench.cfg.design, bench.latency, bench.depth, bench.cfg.seed)
    await bench.start()
    return bench


@cocotb.test()
async def one_sample_per_clock(dut):
    """No pause on either side: one frame of samples is accepted on consecutive clocks and the
    results leave on consecutive clocks (initiation interval 1, no stall): each result exactly
    ``latency`` clocks after its sample (a channel top: the sample of a present channel)."""
    bench = await _bench(dut)
    count = max(200, 4 * bench.depth)
    cols = bench.stimulus(bench.cfg.rng(1), count)
    a_fire, s_fire, m_fire, stall = [], [], [], [0]

    async def watch():
        cyc = 0
        while True:
            await RisingEdge(dut.aclk)
            await ReadOnly()
            cyc += 1
            if dut.s_axis_tvalid.value and dut.s_axis_tready.value:
                a_fire.append(cyc)
                if not bench.tid or int(dut.s_axis_tid.value) < bench.channels:
                    s_fire.append(cyc)
            elif dut.s_axis_tvalid.value:
                stall[0] += 1
            if dut.m_axis_tvalid.value and dut.m_axis_tready.value:
                m_fire.append(cyc)

    watcher = cocotb.start_soon(watch())
    await bench.stream("one_per_clock", cols, max_beats=count)
    watcher.cancel()
    assert len(a_fire) == count and len(s_fire) == len(m_fire) == int(bench.present(cols).sum())
    assert a_fire[-1] - a_fire[0] == count - 1, "the input stalled"
    assert stall[0] == 0, f"s_axis_tready was low for {stall[0]} clocks with tvalid high"
    assert m_fire[0] - s_fire[0] == bench.latency, \
        f"first result {m_fire[0] - s_fire[0]} clocks after its sample, meta says {bench.latency}"
    late = [(a, b) for a, b in zip(s_fire, m_fire) if b - a != bench.latency]
    assert not late, f"{len(late)} results not {bench.latency} clocks after their sample: {late[:3]}"


@cocotb.test()
async def random_valid_gaps(dut):
    """Random tvalid gaps (source pauses 40 % of clocks), sink always ready."""
    bench = await _bench(dut)
    rng = bench.cfg.rng(2)
    cols = bench.stimulus(rng, bench.cfg.short_samples)
    await bench.stream("valid_gaps", cols, src_pause=random_pauses(rng, 0.4), rng=rng)


@cocotb.test()
async def random_backpressure(dut):
    """Random tready back-pressure (sink pauses 50 % of clocks), source always valid."""
    bench = await _bench(dut)
    rng = bench.cfg.rng(3)
    cols = bench.stimulus(rng, bench.cfg.short_samples)
    await bench.stream("backpressure", cols, sink_pause=random_pauses(rng, 0.5), rng=rng)


@cocotb.test()
async def bursty_both_sides(dut):
    """Bursts and stalls on both sides, stalls longer than the FIFO (fills it, drains it)."""
    bench = await _bench(dut)
    rng = bench.cfg.rng(4)
    cols = bench.stimulus(rng, bench.cfg.short_samples)
    longest = 3 * bench.depth
    await bench.stream("bursty", cols, src_pause=bursty_pauses(rng, longest),
                       sink_pause=bursty_pauses(rng, longest), rng=rng)


@cocotb.test()
async def long_random_stream(dut):
    """``TB_RANDOM`` samples, random gaps and back-pressure on both sides at once."""
    bench = await _bench(dut)
    rng = bench.cfg.rng(5)
    cols = bench.stimulus(rng, bench.cfg.random_samples)
    await bench.stream("long_random", cols, src_pause=random_pauses(rng, 0.25),
                       sink_pause=random_pauses(rng, 0.3), rng=rng, max_beats=64)


@cocotb.test()
async def reset_mid_stream(dut):
    """aresetn pulses of 1..4 clocks while samples are in flight and the sink stalls: what was
    accepted before a reset comes out as a prefix (the rest, at most ``fifo_depth``, is lost),
    what is accepted after it matches the golden model from reset (state cleared)."""
    bench = await _bench(dut)
    rng = bench.cfg.rng(6)
    count = bench.cfg.short_samples
    cols = bench.stimulus(rng, count)
    bench.source.set_pause_generator(random_pauses(rng, 0.2))
    bench.sink.set_pause_generator(random_pauses(rng, 0.4))
    # one beat per frame: every accepted and received beat carries its time
    frames, _ = bench.frames(rng, cols, max_beats=1)
    for f in frames:
        bench.source.send_nowait(f)
    resets = []                      # time of the first edge that samples aresetn = 0
    n_resets = 4
    for _ in range(n_resets):
        for _ in range(int(rng.integers(3 * bench.latency, 3 * bench.latency + 60))):
            await RisingEdge(dut.aclk)
        dut.aresetn.value = 0
        await RisingEdge(dut.aclk)
        resets.append(get_sim_time())     # in simulator steps, as the frames' times
        for _ in range(int(rng.integers(0, 4))):
            await RisingEdge(dut.aclk)
        dut.aresetn.value = 1
    await with_timeout(bench.source.wait(), 60 * count * CLOCK_PERIOD_NS, "ns")
    bench.unpause()
    for _ in range(20 * count):
        if bench.accepted.count() == count:
            break
        await RisingEdge(dut.aclk)
    for _ in range(bench.latency + bench.depth + 8):
        await RisingEdge(dut.aclk)
    acc = [bench.accepted.recv_nowait() for _ in range(bench.accepted.count())]
    got = [bench.sink.recv_nowait() for _ in range(bench.sink.count())]
    assert len(acc) == len(frames), f"{len(acc)} of {len(frames)} frames accepted"
    bounds = [-1.0] + resets + [float("inf")]
    lost_total, checked, bad = 0, 0, []
    for seg in range(len(bounds) - 1):
        lo, hi = bounds[seg], bounds[seg + 1]
        a = [f for f in acc if lo < f.sim_time_end <= hi]
        g = [f for f in got if lo < f.sim_time_end <= hi]
        a_cols = bench.unpack_beats(bench.s_layout, a, "in_ch")
        g_cols = bench.unpack_beats(bench.m_layout, g, "out_ch")
        expected = bench.golden(a_cols)
        lost = int(bench.present(a_cols).sum()) - len(g)
        last = seg == len(bounds) - 2
        assert (lost == 0) if last else (0 <= lost <= bench.depth), \
            f"segment {seg}: {len(a)} accepted, {len(g)} out"
        lost_total += lost
        checked += len(g)
        bad += bench.compare(f"reset segment {seg}", a_cols, g_cols,
                             expected={k: v[:len(g)] for k, v in expected.items()})
    assert lost_total > 0, "no sample was in flight at any reset"
    absent = count - int(bench.present(cols).sum())
    bench.record(stream="reset_mid_stream", sent=count, accepted=count, received=len(got),
                 absent=absent, lost_at_reset=lost_total, resets=len(resets), mismatches=len(bad),
                 checked_valid=checked)
    assert not bad, f"{len(bad)} mismatches, first: " + "; ".join(bad[:5])
