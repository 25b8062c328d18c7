"""The register map (``hdl_gen.regmap``) and the register bank (``hdl_gen.regbank``) without a
Verilog simulator: the layout, its JSON, SystemRDL and C header, the refusals of bad
parameters, and a few cycle-exact checks in ``amaranth.sim``. The cocotbext-axi bench of the
bank is ``tb/axil``.
"""

import json
import re
import shutil
import subprocess

import pytest
from amaranth.back import verilog
from amaranth.hdl import ClockDomain, Module
from amaranth.sim import Simulator

from hdl_gen.regbank import RegisterBank
from hdl_gen.regmap import Field, cheader_available, layout, rdl_available

__all__ = []

FIELDS = (Field("s5", 5, signed=True, init=-3), Field("u17", 17, init=0x12345),
          Field("s32", 32, signed=True, init=-5), Field("s40", 40, signed=True, init=-(1 << 38) + 5))

_NO_RDL = "systemrdl-compiler is not installed (pip install 'systemrdl-compiler>=1.29,<2')"
_NO_CHEADER = ("peakrdl-cheader is not installed (pip install 'systemrdl-compiler>=1.29,<2' "
               "'peakrdl-cheader>=1.1,<2')")


# --- the map ---------------------------------------------------------------------------------

def test_layout_places_commit_then_the_fields_low_word_first():
    rmap = layout(FIELDS, 8)
    assert rmap.to_dict() == {
        "bus": "axi4-lite", "data_width": 32, "addr_width": 8, "commit_addr": 0,
        "registers": [
            {"name": "s5", "addr": 4, "bits": 5, "signed": True, "field": "s5"},
            {"name": "u17", "addr": 8, "bits": 17, "signed": False, "field": "u17"},
            {"name": "s32", "addr": 12, "bits": 32, "signed": True, "field": "s32"},
            {"name": "s40_w0", "addr": 16, "bits": 32, "signed": True, "field": "s40"},
            {"name": "s40_w1", "addr": 20, "bits": 8, "signed": True, "field": "s40"}]}
    json.dumps(rmap.to_dict())
    # the narrowest address ports hold the 6 words (24 bytes): 5 bits
    assert layout(FIELDS).addr_width == 5
    assert [r.name for r in layout([Field("x", 65)]).registers] == ["x_w0", "x_w1", "x_w2"]
    assert [r.bits for r in layout([Field("x", 65)]).registers] == [32, 32, 1]


@pytest.mark.parametrize("make, message", [
    (lambda: layout(FIELDS, 4), "addr_width must be an integer in [5, 32] for 6 words, not 4"),
    (lambda: layout(FIELDS, 33), "addr_width must be an integer in [5, 32]"),
    (lambda: layout([]), "fields must be a non-empty sequence"),
    (lambda: layout([Field("a", 3), Field("a", 4)]), "field names must be unique"),
    (lambda: layout([Field("a", 3), Field("A", 4)]), "field names must be unique, also ignoring case"),
    (lambda: layout([Field("a", 40), Field("a_w1", 4)]), "register name 'a_w1' is taken twice"),
    (lambda: Field("9a", 3), "field name must be an identifier"),
    (lambda: Field("reg", 3), "field name 'reg' is reserved"),
    (lambda: Field("commit", 3), "field name 'commit' is reserved"),
    (lambda: Field("a", 0), "field a: width must be an integer in [1, 1024], not 0"),
    (lambda: Field("a", 5, signed=True, init=16), "field a: init must be an integer in [-16, 15]"),
    (lambda: Field("a", 5, init=-1), "field a: init must be an integer in [0, 31], not -1"),
    (lambda: RegisterBank(FIELDS, switch_interval=0),
     "switch_interval must be an integer in [1, 65536], not 0"),
    (lambda: layout(FIELDS).to_rdl("addrmap"), "module must be an identifier"),
])
def test_bad_parameters_are_refused_in_one_line(make, message):
    with pytest.raises(ValueError) as info:
        make()
    text = str(info.value)
    assert message in text and "\n" not in text


@pytest.mark.skipif(not rdl_available(), reason=_NO_RDL)
def test_rdl_compiles_and_says_what_the_dict_says():
    rmap = layout(FIELDS, 8)
    root = rmap.compile_rdl("tunable")
    regs = {r.inst_name: r for r in root.top.registers()}
    assert regs["commit"].absolute_address == 0
    commit = regs.pop("commit").get_child_by_name("commit")
    assert commit.is_sw_writable and not commit.is_sw_readable and commit.get_property("singlepulse")
    assert [(n, r.absolute_address) for n, r in regs.items()] == \
        [(r.name, r.addr) for r in rmap.registers]
    for r in rmap.registers:
        value = regs[r.name].get_child_by_name("value")
        f = rmap.field(r.field)
        lsb = 32 * rmap.words_of(f.name).index(r)
        assert (value.width, value.lsb) == (r.bits, 0)
        assert value.get_property("is_signed") is r.signed
        assert value.get_property("reset") == (f.init_bits >> lsb) & ((1 << r.bits) - 1)
        assert regs[r.name].size == 4


@pytest.mark.skipif(not cheader_available(), reason=_NO_CHEADER)
def test_c_header_from_peakrdl(tmp_path):
    header = layout(FIELDS, 8).c_header("tunable")
    assert "#define TUNABLE__S5__VALUE_bw 5" in header
    assert "#define TUNABLE__S40_W1__VALUE_reset 0xc0" in header
    assert "static_assert(sizeof(tunable_t) == 0x18" in header
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc:
        path = tmp_path / "tunable.h"
        path.write_text(header)
        (tmp_path / "use.c").write_text('#include "tunable.h"\n'
                                        "_Static_assert(__builtin_offsetof(tunable_t, s40_w1) == "
                                        "0x14, \"s40_w1 at 0x14\");\n")
        subprocess.run([cc, "-std=c11", "-fsyntax-only", str(tmp_path / "use.c")], check=True)


def test_write_files(tmp_path):
    paths = layout(FIELDS, 8).write_files(tmp_path, "tunable")
    names = sorted(p.split("/")[-1] for p in paths)
    want = {"tunable.rdl", "tunable_regs.json"} | ({"tunable_regs.h"} if cheader_available() else set())
    assert set(names) == want
    assert json.loads((tmp_path / "tunable_regs.json").read_text()) == layout(FIELDS, 8).to_dict()
    again = tmp_path / "again"
    layout(FIELDS, 8).write_files(again, "tunable")
    for name in names:
        assert (again / name).read_text() == (tmp_path / name).read_text()
        assert str(tmp_path) not in (tmp_path / name).read_text()


# --- the bank in amaranth.sim ----------------------------------------------------------------

def _run(bank, bench):
    m = Module()
    m.domains.sync = cd = ClockDomain()
    m.submodules.bank = bank
    sim = Simulator(m)
    sim.add_clock(1e-6)

    async def testbench(ctx):
        await bench(ctx, cd.rst)

    sim.add_testbench(testbench)
    sim.run()


async def _write(ctx, bank, addr, data, strb=0b1111, *, hold_b=0):
    """AW and W together; returns (bresp, active s5 before the B edge, after it, committed in
    the cycle after it). BREADY held low for ``hold_b`` cycles of BVALID."""
    ctx.set(bank.s_axil_awaddr, addr)
    ctx.set(bank.s_axil_wdata, data)
    ctx.set(bank.s_axil_wstrb, strb)
    ctx.set(bank.s_axil_awvalid, 1)
    ctx.set(bank.s_axil_wvalid, 1)
    assert ctx.get(bank.s_axil_awready) and ctx.get(bank.s_axil_wready)
    await ctx.tick()
    ctx.set(bank.s_axil_awvalid, 0)
    ctx.set(bank.s_axil_wvalid, 0)
    waited = 0
    while not ctx.get(bank.s_axil_bvalid):
        await ctx.tick()
    while waited < hold_b:
        assert ctx.get(bank.committed) == 0
        await ctx.tick()
        waited += 1
        assert ctx.get(bank.s_axil_bvalid)
    before = ctx.get(bank.active_s5)
    resp = ctx.get(bank.s_axil_bresp)
    ctx.set(bank.s_axil_bready, 1)
    await ctx.tick()
    ctx.set(bank.s_axil_bready, 0)
    return resp, before, ctx.get(bank.active_s5), ctx.get(bank.committed)


@pytest.mark.parametrize("interval", [1, 2, 3])
def test_switch_at_the_b_handshake_and_strobe_of_lane_0(interval):
    bank = RegisterBank(FIELDS, 8, switch_interval=interval)

    async def bench(ctx, rst):
        await ctx.tick()
        assert ctx.get(bank.active_s5) == -3 and ctx.get(bank.previous_s5) == -3
        assert await _write(ctx, bank, 4, 0xFFFFFFF9) == (0, -3, -3, 0)     # shadow only
        # bit 0 set, but byte lane 0 disabled: not a commit
        assert await _write(ctx, bank, 0, 0xFFFFFFFF, 0b1110) == (0, -3, -3, 0)
        # a commit whose B waits 5 cycles: old values until the B edge, new ones after it
        assert await _write(ctx, bank, 0, 1, 0b0001, hold_b=5) == (0, -3, -7, 1)
        assert ctx.get(bank.previous_s5) == -3 and ctx.get(bank.bank) == 1
        await ctx.tick()
        assert ctx.get(bank.committed) == 0
        # unmapped: SLVERR
        assert (await _write(ctx, bank, 0x40, 1))[0] == 0b10
        # rst changes no bank; a commit after it still works
        ctx.set(bank.s_axil_awaddr, 4)
        ctx.set(bank.s_axil_wdata, 5)
        ctx.set(bank.s_axil_wstrb, 0b1111)
        ctx.set(bank.s_axil_awvalid, 1)
        ctx.set(bank.s_axil_wvalid, 1)
        ctx.set(rst, 1)
        for _ in range(3):
            await ctx.tick()
        ctx.set(rst, 0)
        ctx.set(bank.s_axil_awvalid, 0)
        ctx.set(bank.s_axil_wvalid, 0)
        assert ctx.get(bank.active_s5) == -7 and ctx.get(bank.bank) == 1
        assert not ctx.get(bank.s_axil_bvalid)           # the write at the reset edges is lost
        assert await _write(ctx, bank, 0, 1) == (0, -7, -7, 1)
        assert ctx.get(bank.bank) == 0 and ctx.get(bank.previous_s5) == -7

    _run(bank, bench)


def test_banks_are_reset_less_registers_with_initial_values():
    text = verilog.convert(RegisterBank(FIELDS, 8), name="rb", emit_src=False)
    assert "reg signed [4:0] active_s5 = 5'h1d;" in text
    assert "reg signed [39:0] previous_s40 = 40'hc000000005;" in text
    assert "reg [16:0] shadow_u17 = 17'h12345;" in text
    # the next values of the reset-less registers are continuous assignments: defined from
    # time 0 (a process is evaluated only once one of its inputs changes, and an edge before
    # that would load X)
    lines = [ln.strip() for ln in text.splitlines()]
    for reg in ("active_s5", "previous_s40", "shadow_s5", "shadow_s40", "bank"):
        d = next(ln for ln in lines if ln.startswith(f"{reg} <= ")).split("<=")[1].strip(" ;")
        wires = re.findall(r"\\\$\d+", d)
        assert wires, (reg, d)
        for w in wires:
            assert any(re.match(rf"assign {re.escape(w)}\s+= ", ln) for ln in lines), (reg, w)
