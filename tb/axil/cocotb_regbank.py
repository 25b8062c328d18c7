"""cocotb tests of the AXI4-Lite register bank (:mod:`tb.axil.design`) with cocotbext-axi.

An :class:`~cocotbext.axi.AxiLiteMaster` on ``s_axil`` drives the bus; pause generators on its
AW, W, B and R channels give AW and W in any order and BREADY/RREADY held low. A
:class:`Monitor` samples every bus signal and every output in every cycle (after
``RisingEdge(clk)`` and ``ReadOnly()``) and keeps a Python model of the bank as
``docs/regbank.md`` states it, built from the fields' widths, signedness and power-up values
alone:

- a write is accepted at the edge at which the later of its AW and W handshakes completes;
  the shadow bank takes its enabled byte lanes there; its response must follow in the next
  cycle (a commit's may wait for ``switch_interval``) with OKAY, or SLVERR when unmapped;
- a read returns the shadow bank as it was before its AR edge (0 and SLVERR when unmapped);
- a commit's switch edge is the edge of its B handshake: ``active_*`` take the shadow bank,
  ``previous_*`` the old ``active_*``, ``bank`` toggles, ``committed`` is high in the next
  cycle; two switch edges are at least ``switch_interval`` edges apart;
- nothing happens to the banks at an edge at which ``rst`` is high;
- ``probe_*`` in the cycle after edge n equals the model's ``active_*`` of the cycle before
  edge n - ``probe_latency``.

Every output is compared with the model in every cycle; a test fails on the first differences.
The model lives for the whole simulator run (the banks survive from test to test, as they do
in the hardware); each test starts with a reset.

Configuration: ``TB_META`` (the top's JSON, :func:`tb.axil.design.demo_design`), ``TB_SEED``,
``TB_AXIL_SKEW`` (empty; ``late``: the model switches one edge after the B handshake;
``accept``: at the commit's acceptance. Each makes a correct bank fail: the check that the
bench can fail), ``TB_SUMMARY``.
"""

import json
import logging
import os
import random
import warnings
from collections import deque

import cocotb
from cocotb.clock import Clock
from cocotb.triggers import ReadOnly, RisingEdge, Timer
from cocotbext.axi import AxiLiteBus, AxiLiteMaster, AxiResp

__all__ = ["FieldModel", "BankModel", "Monitor", "word_value"]

# cocotbext-axi 0.1.28 still calls cocotb 1.x APIs (setimmediatevalue) that cocotb 2.1 marks
# deprecated; the benches run with DeprecationWarning as an error, so these calls, and only
# those made from cocotbext.axi, are let through.
warnings.filterwarnings("ignore", category=DeprecationWarning, module=r"cocotbext\.axi")

CLOCK_PERIOD_NS = 10
OKAY, SLVERR = 0, 2
#: Errors a test reports before it stops comparing.
MAX_REPORTS = 12


def _meta():
    with open(os.environ["TB_META"]) as fh:
        return json.load(fh)


class FieldModel:
    """One field as declared (name, width, signed, init)."""

    def __init__(self, d):
        self.name, self.width, self.signed, self.init = d["name"], d["width"], d["signed"], d["init"]
        self.mask = (1 << self.width) - 1

    def value(self, bits):
        bits &= self.mask
        return bits - (1 << self.width) if self.signed and bits >> (self.width - 1) else bits


def word_value(field, bits, word, nbits):
    """The 32-bit word ``word`` (of ``nbits`` field bits) of a field holding ``bits``, as read."""
    raw = (bits >> (32 * word)) & ((1 << nbits) - 1)
    if field.signed and nbits < 32 and raw >> (nbits - 1):
        raw |= ((1 << 32) - 1) ^ ((1 << nbits) - 1)
    return raw


class BankModel:
    """The bank's state as the contract defines it: shadow, active and previous banks, ``bank``."""

    def __init__(self, meta):
        self.fields = [FieldModel(d) for d in meta["fields"]]
        self.by_name = {f.name: f for f in self.fields}
        rmap = meta["regmap"]
        self.addr_width = rmap["addr_width"]
        self.commit_word = rmap["commit_addr"] >> 2
        self.words = {}                 # word index -> (field, word of the field, bits)
        count = {}
        for r in rmap["registers"]:
            f = self.by_name[r["field"]]
            i = count.get(f.name, 0)
            count[f.name] = i + 1
            self.words[r["addr"] >> 2] = (f, i, r["bits"])
        self.shadow = {f.name: f.init & f.mask for f in self.fields}
        self.active = dict(self.shadow)
        self.previous = dict(self.shadow)
        self.bank = 0

    def word_index(self, addr):
        return (addr & ((1 << self.addr_width) - 1)) >> 2

    def mapped(self, addr):
        w = self.word_index(addr)
        return w == self.commit_word or w in self.words

    def read(self, addr):
        """(rdata, rresp) of a read of ``addr`` now."""
        w = self.word_index(addr)
        if w == self.commit_word:
            return 0, OKAY
        if w not in self.words:
            return 0, SLVERR
        f, i, nbits = self.words[w]
        return word_value(f, self.shadow[f.name], i, nbits), OKAY

    def write(self, addr, data, strb):
        """Apply an accepted write to the shadow bank; return (bresp, is_commit)."""
        w = self.word_index(addr)
        if w == self.commit_word:
            return OKAY, bool(strb & 1 and data & 1)
        if w not in self.words:
            return SLVERR, False
        f, i, nbits = self.words[w]
        lanes = sum(0xFF << (8 * j) for j in range(4) if strb >> j & 1) & ((1 << nbits) - 1)
        old = self.shadow[f.name]
        word = (old >> (32 * i)) & ((1 << nbits) - 1)
        word = (word & ~lanes) | (data & lanes)
        self.shadow[f.name] = (old & ~(((1 << nbits) - 1) << (32 * i))) | (word << (32 * i))
        return OKAY, False

    def switch(self):
        self.previous = dict(self.active)
        self.active = dict(self.shadow)
        self.bank ^= 1


_SIGNALS = ("rst", "s_axil_awvalid", "s_axil_awready", "s_axil_awaddr", "s_axil_wvalid",
            "s_axil_wready", "s_axil_wdata", "s_axil_wstrb", "s_axil_bvalid", "s_axil_bready",
            "s_axil_bresp", "s_axil_arvalid", "s_axil_arready", "s_axil_araddr",
            "s_axil_rvalid", "s_axil_rready", "s_axil_rdata", "s_axil_rresp", "bank",
            "committed")


class Monitor:
    """Every cycle: the model's events at the edge, then every output against the model.

    Parameters
    ----------
    dut
    model : BankModel
        Kept from test to test.
    meta : dict
    skew : str
        ``""``, ``"late"`` or ``"accept"`` (see the module's docstring).
    """

    def __init__(self, dut, model, meta, skew=""):
        self.dut, self.model, self.skew = dut, model, skew
        self.latency = meta["probe_latency"]
        self.interval = meta["switch_interval"]
        self.handles = {n: getattr(dut, n) for n in _SIGNALS}
        self.outputs = [(f, getattr(dut, f"active_{f.name}"), getattr(dut, f"previous_{f.name}"),
                         getattr(dut, f"probe_{f.name}")) for f in model.fields]
        self.edge = 0
        self.aw_q, self.w_q = deque(), deque()
        self.b_q = deque()            # (bresp, is_commit, edge accepted)
        self.r_q = deque()            # (rdata, rresp)
        self.late_switch = False
        self.committed = 0
        self.last_switch = None
        # the probe's view: the model's active bank of the last cycles (the reset before the
        # monitor starts is longer than the probe, so these all equal the present bank)
        self.history = deque([dict(model.active)] * (self.latency + 2), maxlen=self.latency + 2)
        self.errors = []
        self.counts = {"cycles": 0, "writes": 0, "reads": 0, "b_checked": 0, "r_checked": 0,
                       "switches": 0, "committed_pulses": 0, "aw_first": 0, "w_first": 0,
                       "together": 0, "slverr": 0, "reset_edges": 0, "bready_low_waits": 0,
                       "b_dropped": 0, "r_dropped": 0}
        self.switch_edges = []
        self._aw_edge = deque()
        self._w_edge = deque()
        self._stop = False
        self._task = None

    def start(self):
        self._task = cocotb.start_soon(self._run())
        return self

    async def stop(self):
        """Stop at the next cycle and wait for it."""
        self._stop = True
        await self._task

    def _sample(self):
        out = {}
        for n, h in self.handles.items():
            v = h.value
            # the master drives X on an idle channel's payload: None until it is valid
            out[n] = int(v) if v.is_resolvable else None
        return out

    def _error(self, text):
        if len(self.errors) < MAX_REPORTS:
            self.errors.append(f"edge {self.edge}: {text}")

    def _at_edge(self, p):
        """The events of the edge that ends the cycle sampled as ``p``."""
        self.edge += 1
        model, c = self.model, self.counts
        if self.late_switch:
            model.switch()
            self.late_switch = False
        if p["rst"]:
            c["reset_edges"] += 1
            c["b_dropped"] += len(self.b_q)
            c["r_dropped"] += len(self.r_q)
            self.aw_q.clear(), self.w_q.clear(), self.b_q.clear(), self.r_q.clear()
            self._aw_edge.clear(), self._w_edge.clear()
            self.committed = 0
            return
        committed = 0
        if p["s_axil_bvalid"] and p["s_axil_bready"]:
            if not self.b_q:
                self._error("B handshake without an accepted write")
            else:
                resp, commit, _ = self.b_q.popleft()
                c["b_checked"] += 1
                if p["s_axil_bresp"] != resp:
                    self._error(f"BRESP {p['s_axil_bresp']}, expected {resp}")
                if commit:
                    if self.last_switch is not None and \
                            self.edge - self.last_switch < self.interval:
                        self._error(f"switch {self.edge - self.last_switch} edges after the "
                                    f"previous one (switch_interval {self.interval})")
                    self.last_switch = self.edge
                    self.switch_edges.append(self.edge)
                    c["switches"] += 1
                    committed = 1
                    if self.skew == "late":
                        self.late_switch = True
                    elif self.skew != "accept":
                        model.switch()
        elif p["s_axil_bvalid"] and self.b_q and self.b_q[0][1]:
            c["bready_low_waits"] += 1
        if p["s_axil_rvalid"] and p["s_axil_rready"]:
            if not self.r_q:
                self._error("R handshake without a read")
            else:
                data, resp = self.r_q.popleft()
                c["r_checked"] += 1
                if (p["s_axil_rdata"], p["s_axil_rresp"]) != (data, resp):
                    self._error(f"read returned 0x{p['s_axil_rdata']:08x} resp "
                                f"{p['s_axil_rresp']}, expected 0x{data:08x} resp {resp}")
        if p["s_axil_arvalid"] and p["s_axil_arready"]:
            self.r_q.append(model.read(p["s_axil_araddr"]))
            c["reads"] += 1
        if p["s_axil_awvalid"] and p["s_axil_awready"]:
            self.aw_q.append(p["s_axil_awaddr"])
            self._aw_edge.append(self.edge)
        if p["s_axil_wvalid"] and p["s_axil_wready"]:
            self.w_q.append((p["s_axil_wdata"], p["s_axil_wstrb"]))
            self._w_edge.append(self.edge)
        while self.aw_q and self.w_q:
            addr = self.aw_q.popleft()
            data, strb = self.w_q.popleft()
            ea, ew = self._aw_edge.popleft(), self._w_edge.popleft()
            c["aw_first" if ea < ew else "w_first" if ew < ea else "together"] += 1
            resp, commit = model.write(addr, data, strb)
            c["writes"] += 1
            c["slverr"] += resp == SLVERR
            self.b_q.append((resp, commit, self.edge))
            if commit and self.skew == "accept":
                model.switch()
        self.committed = committed

    def _compare(self, s):
        """Outputs of the cycle after the edge against the model."""
        model = self.model
        c = self.counts
        c["cycles"] += 1
        self.history.append(dict(model.active))
        c["committed_pulses"] += s["committed"]
        if s["committed"] != self.committed:
            self._error(f"committed = {s['committed']}, expected {self.committed}")
        if s["bank"] != model.bank:
            self._error(f"bank = {s['bank']}, expected {model.bank}")
        probe_bank = self.history[0]       # the cycle before edge (this edge - latency)
        for f, act, prev, probe in self.outputs:
            got = (act.value, prev.value, probe.value)
            if not all(v.is_resolvable for v in got):
                self._error(f"{f.name}: active, previous, probe = {tuple(map(str, got))}")
                continue
            got = tuple(v.to_signed() if f.signed else v.to_unsigned() for v in got)
            want = (f.value(model.active[f.name]), f.value(model.previous[f.name]),
                    f.value(probe_bank[f.name]))
            if got != want:
                self._error(f"{f.name}: active, previous, probe = {got}, expected {want}")
        # the handshake rules the contract states
        if s["s_axil_bvalid"] and not self.b_q:
            self._error("BVALID high with no accepted write")
        if self.b_q and not s["s_axil_bvalid"] and not s["rst"]:
            resp, commit, accepted = self.b_q[0]
            due = not commit or self.last_switch is None or \
                self.edge - self.last_switch >= self.interval - 1
            if due:
                self._error("BVALID low in the cycle after the write was accepted" if not commit
                            else "a commit's BVALID held back beyond switch_interval")
        if self.b_q and (s["s_axil_awready"] or s["s_axil_wready"]):
            self._error("AWREADY/WREADY high while a write is being answered")
        if bool(self.r_q) != bool(s["s_axil_rvalid"]):
            self._error(f"RVALID = {s['s_axil_rvalid']} with {len(self.r_q)} reads pending")
        if s["s_axil_arready"] == s["s_axil_rvalid"]:
            self._error("ARREADY is not the complement of RVALID")

    async def _run(self):
        clk = self.dut.clk
        await ReadOnly()
        prev = self._sample()
        while not self._stop:
            await RisingEdge(clk)
            await ReadOnly()
            cur = self._sample()
            self._at_edge(prev)
            self._compare(cur)
            prev = cur

    def record(self, name):
        """Append the counts to ``TB_SUMMARY`` (one JSON line)."""
        path = os.environ.get("TB_SUMMARY")
        if path:
            with open(path, "a") as fh:
                fh.write(json.dumps({"stream": name, "mismatches": len(self.errors),
                                     **self.counts}) + "\n")

    def assert_ok(self):
        assert not self.errors, "model and bank differ:\n  " + "\n  ".join(self.errors)


# --- the bench -----------------------------------------------------------------------------------

_MODEL = None


class Bench:
    """Clock, reset, the master and the monitor of one test."""

    def __init__(self, dut, name):
        global _MODEL
        self.dut, self.name = dut, name
        self.meta = _meta()
        if _MODEL is None:
            _MODEL = BankModel(self.meta)
        self.model = _MODEL
        seed = int(os.environ.get("TB_SEED", "") or 2024)
        self.rng = random.Random(f"{seed}-{name}")
        self.regs = {r["name"]: r for r in self.meta["regmap"]["registers"]}
        self.commit_addr = self.meta["regmap"]["commit_addr"]
        self.fields = self.model.fields
        self.monitor = None
        self.master = None

    async def start(self):
        dut = self.dut
        for n in ("s_axil_awvalid", "s_axil_wvalid", "s_axil_arvalid", "s_axil_bready",
                  "s_axil_rready", "s_axil_awaddr", "s_axil_araddr", "s_axil_wdata",
                  "s_axil_wstrb"):
            getattr(dut, n).value = 0
        dut.rst.value = 1
        # the inputs settle before the first edge (an edge with X inputs would make the
        # simulated banks X: the Verilog's multiplexers propagate X)
        await Timer(1, unit="ns")
        Clock(dut.clk, CLOCK_PERIOD_NS, unit="ns").start()
        for _ in range(self.meta["probe_latency"] + 4):
            await RisingEdge(dut.clk)
        self.monitor = Monitor(dut, self.model, self.meta,
                               os.environ.get("TB_AXIL_SKEW", "").strip()).start()
        logging.getLogger("cocotb.regbank_demo.s_axil").setLevel(logging.WARNING)
        self.master = AxiLiteMaster(AxiLiteBus.from_prefix(dut, "s_axil"), dut.clk, dut.rst)
        await self.cycles(2)
        dut.rst.value = 0
        await self.cycles(2)

    async def cycles(self, n):
        for _ in range(n):
            await RisingEdge(self.dut.clk)

    async def finish(self):
        await self.master.wait()
        await self.cycles(self.meta["probe_latency"] + 3)
        await self.monitor.stop()
        self.monitor.record(self.name)
        self.monitor.assert_ok()
        assert self.monitor.counts["cycles"] > 0
        return self.monitor.counts

    def pause(self, *channels, p=None, value=None):
        """Random pauses with probability ``p``, or a fixed ``value``, on the named channels
        (``aw``, ``w``, ``b``, ``r``); ``p`` and ``value`` None: no pause."""
        ifs = {"aw": self.master.write_if.aw_channel, "w": self.master.write_if.w_channel,
               "b": self.master.write_if.b_channel, "r": self.master.read_if.r_channel}
        for ch in channels:
            if p is not None:
                rng = random.Random(self.rng.random())
                ifs[ch].set_pause_generator(iter(lambda: rng.random() < p, None))
            else:
                ifs[ch].clear_pause_generator()
                ifs[ch].pause = bool(value)

    async def write(self, addr, value, nbytes=4):
        resp = await self.master.write(addr, int(value).to_bytes(nbytes, "little"))
        return int(resp.resp)

    async def write_word(self, addr, word):
        return await self.write(addr, word & 0xFFFFFFFF)

    async def read_word(self, addr):
        resp = await self.master.read(addr, 4)
        return int.from_bytes(resp.data, "little"), int(resp.resp)

    async def commit(self, word=1):
        return await self.write_word(self.commit_addr, word)

    def words_of(self, f):
        return [r for r in self.meta["regmap"]["registers"] if r["field"] == f.name]

    async def write_field(self, f, value):
        """Write every word of field ``f`` with ``value`` (in its range)."""
        bits = value & f.mask
        for i, r in enumerate(self.words_of(f)):
            assert await self.write_word(r["addr"], bits >> (32 * i)) == OKAY

    async def read_field(self, f):
        bits = 0
        for i, r in enumerate(self.words_of(f)):
            word, resp = await self.read_word(r["addr"])
            assert resp == OKAY
            want_ext = word_value(f, word, 0, r["bits"])
            assert word == want_ext, (f"{r['name']}: 0x{word:08x} is not a {r['bits']}-bit value "
                                      f"{'sign' if f.signed else 'zero'}-extended")
            bits |= (word & ((1 << r["bits"]) - 1)) << (32 * i)
        return f.value(bits)

    async def active(self):
        """The active outputs as the top shows them after the present edge (in ``ReadOnly``)."""
        await ReadOnly()
        out = {}
        for f in self.fields:
            v = getattr(self.dut, f"active_{f.name}").value
            out[f.name] = v.to_signed() if f.signed else v.to_unsigned()
        return out

    def random_value(self, f):
        lo = -(1 << (f.width - 1)) if f.signed else 0
        return self.rng.randint(lo, lo + f.mask)


# --- the tests -----------------------------------------------------------------------------------

@cocotb.test()
async def power_up_values(dut):
    """Every register reads its field's init (extended), the commit register 0; the active and
    previous banks show the inits (the monitor, from the first cycle)."""
    tb = Bench(dut, "power_up_values")
    await tb.start()
    for f in tb.fields:
        assert await tb.read_field(f) == f.init, f.name
    assert await tb.active() == {f.name: f.init for f in tb.fields}
    assert await tb.read_word(tb.commit_addr) == (0, OKAY)
    await tb.finish()


@cocotb.test()
async def shadow_readback_and_strobes(dut):
    """Full words and single bytes/halves (partial WSTRB) read back as written; the bits above a
    field are ignored and read as its extension; the active bank does not move."""
    tb = Bench(dut, "shadow_readback_and_strobes")
    await tb.start()
    before = await tb.active()
    expect = {f.name: await tb.read_field(f) for f in tb.fields}
    for f in tb.fields:
        for _ in range(3):
            v = tb.random_value(f)
            # garbage above the field in its top word must be ignored
            bits = v & f.mask
            for i, r in enumerate(tb.words_of(f)):
                word = (bits >> (32 * i)) & 0xFFFFFFFF
                if r["bits"] < 32:
                    word |= tb.rng.getrandbits(32) & ~((1 << r["bits"]) - 1) & 0xFFFFFFFF
                assert await tb.write_word(r["addr"], word) == OKAY
            expect[f.name] = v
            assert await tb.read_field(f) == v, f.name
    lanes_seen = set()
    for _ in range(40):
        f = tb.rng.choice(tb.fields)
        i = tb.rng.randrange(len(tb.words_of(f)))
        r = tb.words_of(f)[i]
        off = tb.rng.randrange(4)
        n = tb.rng.randint(1, 4 - off)
        data = tb.rng.getrandbits(8 * n)
        assert await tb.write(r["addr"] + off, data, n) == OKAY
        lanes_seen.add((off, n))
        keep = (1 << r["bits"]) - 1              # the field's bits in this word
        lanes = ((1 << (8 * n)) - 1) << (8 * off)
        bits = expect[f.name] & f.mask
        word = (bits >> (32 * i)) & keep
        word = ((word & ~lanes) | ((data << (8 * off)) & lanes)) & keep
        bits = (bits & ~(keep << (32 * i))) | (word << (32 * i))
        expect[f.name] = f.value(bits)
        assert await tb.read_field(f) == expect[f.name], (f.name, off, n)
    assert len(lanes_seen) >= 6, lanes_seen
    assert await tb.active() == before
    await tb.finish()


@cocotb.test()
async def unmapped_addresses(dut):
    """Unmapped words answer SLVERR: writes change nothing, reads return 0."""
    tb = Bench(dut, "unmapped_addresses")
    await tb.start()
    before = {f.name: await tb.read_field(f) for f in tb.fields}
    top = max(r["addr"] for r in tb.regs.values())
    span = 1 << tb.meta["regmap"]["addr_width"]
    unmapped = sorted({top + 4, span - 4} | {tb.rng.randrange(top + 4, span, 4)
                                             for _ in range(6)})
    for addr in unmapped:
        assert await tb.write_word(addr, tb.rng.getrandbits(32) | 1) == SLVERR, hex(addr)
        assert await tb.read_word(addr) == (0, SLVERR), hex(addr)
        assert await tb.write(addr + 2, 0xFFFF, 2) == SLVERR, hex(addr)
    assert {f.name: await tb.read_field(f) for f in tb.fields} == before
    counts = await tb.finish()
    assert counts["switches"] == 0 and counts["slverr"] == 2 * len(unmapped), counts


@cocotb.test()
async def commit_switch_edge(dut):
    """A full image, a partial image, a second commit, a commit with nothing changed, and writes
    to the commit register that are not commits (bit 0 clear, byte lane 0 disabled)."""
    tb = Bench(dut, "commit_switch_edge")
    await tb.start()
    image = {f.name: tb.random_value(f) for f in tb.fields}
    for f in tb.fields:
        await tb.write_field(f, image[f.name])
    assert await tb.active() != image
    assert await tb.commit() == OKAY
    assert await tb.active() == image
    # partial image: one word of one field
    s40 = next(f for f in tb.fields if f.name == "s40")
    hi = tb.words_of(s40)[1]
    assert await tb.write_word(hi["addr"], 0x7F) == OKAY
    image["s40"] = s40.value((image["s40"] & 0xFFFFFFFF) | (0x7F << 32))
    assert await tb.active() != image
    assert await tb.commit(0xFFFFFFFF) == OKAY
    assert await tb.active() == image
    # nothing changed
    assert await tb.commit() == OKAY
    assert await tb.active() == image
    # not commits: bit 0 clear; byte lane 0 disabled
    u17 = next(f for f in tb.fields if f.name == "u17")
    await tb.write_field(u17, 77)
    assert await tb.commit(0xFFFFFFFE) == OKAY
    assert await tb.write(tb.commit_addr + 1, 0xFFFFFF, 3) == OKAY
    assert await tb.active() == image
    assert await tb.read_word(tb.commit_addr) == (0, OKAY)
    assert await tb.commit() == OKAY
    image["u17"] = 77
    assert await tb.active() == image
    counts = await tb.finish()
    assert counts["switches"] == counts["committed_pulses"] == 4, counts


@cocotb.test()
async def bready_low_delays_switch(dut):
    """With BREADY held low the commit's response waits and the active bank stays; reads of the
    shadow still answer meanwhile; the switch comes at the B handshake."""
    tb = Bench(dut, "bready_low_delays_switch")
    await tb.start()
    old = await tb.active()
    image = {f.name: tb.random_value(f) for f in tb.fields}
    for f in tb.fields:
        await tb.write_field(f, image[f.name])
    tb.pause("b", value=True)
    done = tb.master.init_write(tb.commit_addr, b"\x01\x00\x00\x00")
    await tb.cycles(8)
    assert int(dut.s_axil_bvalid.value) == 1 and int(dut.s_axil_bready.value) == 0
    for _ in range(20):
        await RisingEdge(dut.clk)
        assert await tb.active() == old
    for f in tb.fields:                     # the shadow is readable while B waits
        assert await tb.read_field(f) == image[f.name]
    assert await tb.active() == old
    tb.pause("b", value=False)
    await done.wait()
    assert await tb.active() == image
    counts = await tb.finish()
    assert counts["switches"] == 1 and counts["bready_low_waits"] >= 20, counts


@cocotb.test()
async def back_to_back_commits(dut):
    """Commits as fast as the master can send them: switches exactly switch_interval edges
    apart, and the probe pipeline keeps each sample's bank (the monitor)."""
    tb = Bench(dut, "back_to_back_commits")
    await tb.start()
    events = []
    for k in range(6):
        events.append(tb.master.init_write(tb.regs["u5"]["addr"], bytes([k + 1, 0, 0, 0])))
        events.append(tb.master.init_write(tb.commit_addr, b"\x01\x00\x00\x00"))
        events.append(tb.master.init_write(tb.commit_addr, b"\x01\x00\x00\x00"))
    for e in events:
        await e.wait()
    assert (await tb.active())["u5"] == 6
    counts = await tb.finish()
    edges = tb.monitor.switch_edges
    gaps = [b - a for a, b in zip(edges, edges[1:])]
    assert counts["switches"] == 12 and min(gaps) == tb.meta["switch_interval"], gaps


@cocotb.test()
async def random_traffic(dut):
    """Random writes (mapped and unmapped, any strobes), reads and commits, with random pauses on
    AW, W, B and R: AW before W, W before AW and both together all occur."""
    tb = Bench(dut, "random_traffic")
    await tb.start()
    tb.pause("aw", "w", p=0.5)
    tb.pause("b", "r", p=0.4)
    span = 1 << tb.meta["regmap"]["addr_width"]
    addrs = [r["addr"] for r in tb.regs.values()]
    events = []
    for _ in range(260):
        x = tb.rng.random()
        if x < 0.12:
            events.append(tb.master.init_write(tb.commit_addr,
                                               (tb.rng.getrandbits(32) | 1).to_bytes(4, "little")))
        elif x < 0.65:
            addr = tb.rng.choice(addrs) if tb.rng.random() < 0.9 else tb.rng.randrange(0, span, 4)
            off = tb.rng.randrange(4)
            n = tb.rng.randint(1, 4 - off)
            events.append(tb.master.init_write(addr + off, tb.rng.randbytes(n)))
        else:
            addr = tb.rng.choice(addrs) if tb.rng.random() < 0.9 else tb.rng.randrange(0, span, 4)
            events.append(tb.master.init_read(addr, 4))
        if len(events) > 4:
            await events.pop(0).wait()
    for e in events:
        await e.wait()
    counts = await tb.finish()
    for k in ("aw_first", "w_first", "together", "switches", "bready_low_waits", "slverr"):
        assert counts[k] > 0, (k, counts)
    assert counts["writes"] == counts["b_checked"] and counts["reads"] == counts["r_checked"]


@cocotb.test()
async def reset_keeps_banks(dut):
    """``rst`` in the middle of traffic, with a commit's response pending, resets only the bus:
    the active and shadow banks keep their values, the pending commit is dropped."""
    tb = Bench(dut, "reset_keeps_banks")
    await tb.start()
    image = {f.name: tb.random_value(f) for f in tb.fields}
    for f in tb.fields:
        await tb.write_field(f, image[f.name])
    assert await tb.commit() == OKAY
    staged = {f.name: tb.random_value(f) for f in tb.fields}
    for f in tb.fields:
        await tb.write_field(f, staged[f.name])
    tb.pause("b", "r", value=True)
    tb.master.init_write(tb.commit_addr, b"\x01\x00\x00\x00")
    tb.master.init_read(tb.regs["s32"]["addr"], 4)
    await tb.cycles(6)
    assert int(dut.s_axil_bvalid.value) == 1 and int(dut.s_axil_rvalid.value) == 1
    dut.rst.value = 1
    await tb.cycles(3)
    dut.rst.value = 0
    tb.pause("b", "r", value=False)
    await tb.cycles(2 * tb.meta["switch_interval"])
    assert await tb.active() == image
    for f in tb.fields:
        assert await tb.read_field(f) == staged[f.name]
    assert await tb.commit() == OKAY
    assert await tb.active() == staged
    counts = await tb.finish()
    assert counts["reset_edges"] >= 3 and counts["switches"] == 2, counts
    assert counts["b_dropped"] == 1 and counts["r_dropped"] == 1, counts
