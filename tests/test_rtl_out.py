"""rtl_out/ must be what the generator writes today (regenerate with `make verilog`)."""

from pathlib import Path

from hdl_gen.cli import stale_paper_configs
from hdl_gen.generate import paper_configs

RTL_OUT = Path(__file__).resolve().parent.parent / "rtl_out"


def test_rtl_out_is_up_to_date():
    stale = stale_paper_configs(RTL_OUT)
    assert not stale, f"rtl_out/ is stale ({', '.join(stale)}): run `make verilog`"


def test_rtl_out_holds_the_paper_configurations():
    names = {p.name for p in RTL_OUT.glob("*.v")}
    for want in ("tsfimm_os_n8_t4.v", "tsfimm_p_n8_t4.v", "tsfimm_os_n16_t10.v",
                 "tsfimm_p_n16_t10.v"):
        assert want in names
    assert len(names) == len(paper_configs())
