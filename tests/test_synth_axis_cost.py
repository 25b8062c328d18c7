# amaranth: UnusedElaboratable=no
"""synth.axis_cost: the section of reports/synth.md on the AXI4-Stream wrapper (no tool runs)."""

import csv

from synth import axis_cost

__all__ = []


def _write(path, rows):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=axis_cost.COLUMNS)
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in axis_cost.COLUMNS})


def test_section_from_csv(tmp_path):
    path = tmp_path / "synth_axis.csv"
    assert axis_cost.markdown(path) == ""
    _write(path, [
        {"key": "real:tsfimm:pipeline:8:4:flat:xc6v", "kind": "design", "NR": 100, "NLUT": 1000,
         "NMULT": 49, "core_latency": 4, "v6_estimate_mhz": 13.0, "tool": "Yosys X"},
        {"key": "real:tsfimm:pipeline:8:4:axis:xc6v", "kind": "design", "NR": 117, "NLUT": 1030,
         "NMULT": 49, "core_latency": 4, "fifo_depth": 6, "v6_estimate_mhz": 12.5,
         "tool": "Yosys X"},
        {"key": "standin:4:xc6v", "kind": "wrapper alone", "NR": 57, "NLUT": 25,
         "core_latency": 4, "fifo_depth": 6, "v6_estimate_mhz": 385.0, "tool": "Yosys X"},
        {"key": "standin:4:ecp5", "kind": "wrapper alone", "lut4": 32, "ff": 57,
         "fmax_mhz": 291.2, "tool": "Yosys X; nextpnr Y"},
    ])
    text = axis_cost.markdown(path)
    assert text.startswith("## AXI4-Stream wrapper (`--interface axis`)")
    assert "| tsfimm pipeline | 8 | 4 | 4 | 6 | 100 | 117 | +17 | 1000 | 1030 | +30 | 49 / 49 | " \
           "13.0 | 12.5 |" in text
    # the stand-in's delay line (latency x 10 flip-flops) is taken off
    assert "| 4 | 6 | 17 | 25 | 385.0 | 32 | 17 | 291.2 |" in text
    assert "Tools: Yosys X; nextpnr Y." in text


def test_report_appends_the_section(tmp_path, monkeypatch):
    from synth import report

    _write(tmp_path / "synth_axis.csv", [
        {"key": "standin:4:xc6v", "kind": "wrapper alone", "NR": 57, "NLUT": 25,
         "core_latency": 4, "fifo_depth": 6, "v6_estimate_mhz": 385.0, "tool": "Yosys X"}])
    monkeypatch.setattr(report, "render", lambda *a, **k: "# report\n")
    monkeypatch.setattr(report, "read_rows", lambda p: [])
    monkeypatch.setattr(report.paper, "load_results", lambda p=None: [])
    text = report.write_report(csv_path=str(tmp_path / "synth.csv"),
                               md_path=str(tmp_path / "synth.md"))
    assert text.startswith("# report\n\n## AXI4-Stream wrapper")
    assert (tmp_path / "synth.md").read_text() == text


def test_standin_is_the_wrapper_around_a_delay_line():
    top, text = axis_cost.standin_verilog(3)
    assert top == "axis_standin_l3_w9"
    assert f"module {top}(" in text and "input [31:0] s_axis_tdata;" in text
    assert axis_cost.DelayCore(width=9, latency=3).latency == 3
