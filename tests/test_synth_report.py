"""Report built from a CSV (no synthesis): paper comparison, plane fits, throughput, S_d."""

import csv
import os
import re

import pytest

from synth import paper
from synth.fits import fit_plane
from synth.report import write_report
from synth.results_csv import COLUMNS, merge, read_rows, write_rows

__all__ = []

PAPER_CSV = os.path.join(paper.paper_dir(), "paper_results.csv")


def _paper_rows():
    with open(PAPER_CSV, newline="") as f:
        return list(csv.DictReader(f))


def test_plane_fit_recovers_an_exact_plane():
    n = [8, 8, 12, 12, 16, 16]
    t = [4, 10, 4, 10, 4, 10]
    z = [1000 + 500 * a - 3 * b for a, b in zip(n, t)]
    fit = fit_plane(n, t, z)
    assert fit["a"] == pytest.approx(1000)
    assert fit["b"] == pytest.approx(500)
    assert fit["c"] == pytest.approx(-3)
    assert fit["r2"] == pytest.approx(1.0)


def test_plane_fit_r2_below_one_with_noise():
    fit = fit_plane([8, 8, 12, 12], [4, 10, 4, 10], [10, 12, 15, 11])
    assert 0 <= fit["r2"] < 1


def test_plane_fit_needs_a_plane():
    assert fit_plane([8, 10], [4, 4], [1, 2]) is None
    assert fit_plane([8, 10, 12, 14], [10, 10, 10, 10], [1, 2, 3, 5]) is None   # collinear
    assert fit_plane([8, 10, 12], [4, 4, 10], [1, 2, 3]) is None    # exact, R^2 meaningless


def test_csv_merge_and_order(tmp_path):
    path = str(tmp_path / "s.csv")
    rows = merge([], {"design": "tsfimm", "arch": "pipeline", "N": 8, "T": 4, "NLUT": 5})
    rows = merge(rows, {"design": "tsfimm", "arch": "oneshot", "N": 8, "T": 4, "NLUT": 7})
    rows = merge(rows, {"design": "tsfimm", "arch": "pipeline", "N": 8, "T": 4,
                        "fmax_ecp5_mhz": 3.5})
    write_rows(path, rows)
    back = read_rows(path)
    assert [r["arch"] for r in back] == ["oneshot", "pipeline"]
    assert back[1]["NLUT"] == 5 and back[1]["fmax_ecp5_mhz"] == 3.5
    with open(path) as f:
        assert f.readline().strip().split(",") == COLUMNS


def _fake_csv(path):
    rows = []
    for arch, base in (("oneshot", 2000), ("pipeline", 1500)):
        for n in (8, 10, 12):
            for t in (4, 10):
                rows.append({"design": "tsfimm", "arch": arch, "N": n, "T": t, "rules": 49,
                             "NR": 10 * n, "NLUT": base + 400 * n + 2 * t, "NMULT": 49,
                             "CARRY4": 100, "v6_estimate_ns": 100.0 / (1 + (arch == "pipeline")),
                             "v6_estimate_mhz": 10.0 * (1 + (arch == "pipeline")),
                             "xc6v_tool": "Yosys test"})
    rows.append({"design": "fuzzypi", "arch": "oneshot", "N": 16, "T": 10, "NR": 50,
                 "NLUT": 9000, "NMULT": 49, "v6_estimate_mhz": 8.0, "fmax_ecp5_mhz": 4.0,
                 "ecp5_tool": "nextpnr test"})
    write_rows(path, rows)


def test_report_from_csv(tmp_path):
    csv_path = str(tmp_path / "synth.csv")
    md_path = str(tmp_path / "synth.md")
    _fake_csv(csv_path)
    text = write_report(csv_path=csv_path, md_path=md_path)
    assert open(md_path).read() == text
    assert "ESTIMATE" in text and "Yosys test" in text and "nextpnr test" in text

    # Table 1 row N=8, T=4 beside the paper's row, with the ratio
    p = next(r for r in _paper_rows() if r["variant"] == "TS-FIMM-OS" and r["N"] == "8"
             and r["T"] == "4")
    ours = 2000 + 400 * 8 + 2 * 4
    row = next(ln for ln in text.splitlines() if ln.startswith("| 8 | 4 | 80 |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[3] == p["NR"] and cells[6] == p["NLUT"]
    assert float(cells[7]) == pytest.approx(ours / int(p["NLUT"]), abs=0.005)

    # our NLUT plane fit is exact: a=2000, b=400, c=2 with R^2 = 1
    fit_line = next(ln for ln in text.splitlines()
                    if "TS-FIMM oneshot | NLUT | Yosys xc6v" in ln)
    a, b, c, r2 = (float(x) for x in fit_line.split("|")[4:8])
    assert (a, b, c, r2) == (pytest.approx(2000), pytest.approx(400), pytest.approx(2),
                             pytest.approx(1.0))
    assert os.path.exists(tmp_path / "synth_plane_oneshot_NLUT.png")

    # P over OS speed-up on the estimate is 2 in the fake data
    assert re.search(r"\| tsfimm \| 8 \| 4 \| 2\.00 \|", text)

    # S_d for the first reference, Fuzzy-PI-OS N=16 T=10, ECP5 column, recomputed here
    ref = paper.load_power_references()[0]
    sd = ref["Ng_ref"] * ref["Fclk_ref_mhz"] ** 3 / ((9000 + 49) * 4.0 ** 3)
    line = next(ln for ln in text.splitlines()
                if ln.startswith(f"| {ref['ref']} |") and "| Fuzzy-PI-OS | 16 | 10 |" in ln)
    assert float(line.split("|")[10]) == pytest.approx(sd, rel=1e-2)


def test_power_references_come_from_the_paper_text():
    with open(os.path.join(paper.paper_dir(), "paper_power_table.tex")) as f:
        tex = f.read()
    refs = paper.load_power_references()
    assert len(refs) >= 3
    for r in refs:
        assert f"{r['Ng_ref']:g}" in tex and f"{r['Fclk_ref_mhz']:g}" in tex


def test_paper_sweep_is_every_row_of_the_csv():
    configs = paper.paper_sweep_configs(paper.load_results())
    assert len(configs) == len(_paper_rows())


def test_rule_set_rows_are_kept_apart(tmp_path):
    from synth.sweep import plan

    csv_path = str(tmp_path / "synth.csv")
    md_path = str(tmp_path / "synth.md")
    _fake_csv(csv_path)
    rows = read_rows(csv_path)
    assert {r["rule_set"] for r in rows} == {"all"}          # rows without the column: all
    active = {"design": "tsfimm", "arch": "pipeline", "N": 8, "T": 4, "rule_set": "active",
              "NR": 77, "NLUT": 333, "NMULT": 4}
    rows = merge(rows, active)
    full = next(r for r in rows if (r["arch"], r["N"], r["T"], r["rule_set"]) ==
                ("pipeline", 8, 4, "all"))
    assert full["NLUT"] == 1500 + 400 * 8 + 8 and full["NMULT"] == 49    # not overwritten
    write_rows(csv_path, rows)
    back = read_rows(csv_path)
    assert sum(r["rule_set"] == "active" for r in back) == 1 and len(back) == len(rows)
    text = write_report(csv_path=csv_path, md_path=md_path)
    section = text[text.index("## Active-rule TS-FIMM"):]
    line = next(ln for ln in section.splitlines()
                if ln.startswith("| tsfimm | pipeline | 8 | 4 | binary32 |"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    assert cells[7:10] == ["77", "333", str(full["NLUT"])]
    assert float(cells[11]) == pytest.approx(333 / full["NLUT"], abs=0.005)
    # the paper tables still show the full machine's row
    assert re.search(rf"\| 8 \| 4 \| 80 \| [^|]+ \| [^|]+ \| {full['NLUT']} \|", text)
    # the sweep of the paper's machine does not take an active row for its own
    tasks = plan([("tsfimm", "pipeline", 8, 4)], targets=("xc6v",),
                 rows=[dict(active, NLUT=1)])
    assert len(tasks) == 1
    # nor a row of a many-channels core
    many = dict(active, rule_set="all", channels=3, NLUT=1)
    assert len(plan([("tsfimm", "pipeline", 8, 4)], targets=("xc6v",), rows=[many])) == 1
    assert plan([("tsfimm", "pipeline", 8, 4)], targets=("xc6v",),
                rows=[dict(many, channels=1)]) == []


def test_stale_placements_are_the_rows_whose_cuts_changed():
    from hdl_gen.generate import place_controller
    from synth.report import stale_placements

    pl = place_controller(n=8, t=10, divider="fixed", target="ecp5", fmax=100)
    row = {"design": "tsfimm", "arch": "pipeline", "N": 8, "T": 10, "rule_set": "all",
           "divider": "fixed", "fmax_target_mhz": 100.0, "fmax_target_device": "ecp5",
           "stages": " ".join(pl.stages)}
    old = dict(row, stages="in mfm_r mfm om wm t2 t4 sum fp2f d2 d4 d6 div out")
    paper_row = {"design": "tsfimm", "arch": "pipeline", "N": 8, "T": 10, "stages": None,
                 "fmax_target_mhz": None}
    stale = stale_placements([row, old, paper_row])
    assert len(stale) == 1 and stale[0] is old


def test_dsp_section_lists_current_rows_with_goal_and_older_comparison():
    from hdl_gen.generate import place_controller
    from synth.report import _dsp

    pl = place_controller("tsfimm", n=16, t=10, rules="active", divider="fixed",
                          target="ecp5", fmax=200.0)
    row = {"design": "tsfimm", "arch": "pipeline", "N": 16, "T": 10, "rule_set": "active",
           "divider": "fixed", "fmax_target_mhz": 200.0, "fmax_target_device": "ecp5",
           "stages": " ".join(pl.stages), "latency": pl.latency, "fmax_ecp5_mhz": 201.5,
           "ecp5_lut4": 10, "ecp5_ff": 20, "ecp5_mult18": 8, "ecp5_dp16kd": 0,
           "ecp5_netlist_samples": 100000, "ecp5_netlist_mismatches": 0,
           "est_slowest_after": "t1", "est_fmax_mhz": 141.6}
    old = dict(row, stages="in mfm om wm sum d1 div out", fmax_target_mhz=100.0,
               fmax_ecp5_mhz=115.0, latency=28)
    text = "\n".join(_dsp([old, row]))
    line = next(x for x in text.splitlines() if x.startswith("| tsfimm | active | fixed | 200 |"))
    cells = [c.strip() for c in line.split("|")]
    assert cells[5:8] == ["201.5", "200", "yes"]
    assert "100,000 / 0" in line and "closed by `t1`, 141.6 MHz" in line
    assert ("`python -m synth --target ecp5 --design tsfimm --arch pipeline --rules active "
            "--divider fixed --fmax 200 --n 16 --t 10 --json`") in line
    # the stale row is not a measurement of the table, only the comparison's older row
    assert sum(x.startswith("| tsfimm | active | fixed |") for x in text.splitlines()) == 2
    assert "| 200 → 201.5 | 100 → 115 | 1.75 |" in text
    missed = next(x for x in _dsp([dict(row, fmax_ecp5_mhz=150.0)]) if x.startswith("| tsfimm"))
    assert [c.strip() for c in missed.split("|")][5:8] == ["150", "200", "no"]


def _channel_row(design, c, lut4, **kw):
    row = {"design": design, "arch": "pipeline", "N": 16, "T": 10, "rule_set": "active",
           "channels": c, "divider": "fixed", "fmax_target_mhz": 150.0,
           "fmax_target_device": "ecp5", "stages": "in out", "latency": 43,
           "fmax_ecp5_mhz": 60.0, "ecp5_lut4": lut4, "ecp5_ff": 10 * c, "ecp5_ccu2c": 1,
           "ecp5_mult18": 8, "ecp5_dp16kd": 0, "ecp5_wall_s": 5.0,
           "state_memory": None if c == 1 else "lutram"}
    row.update(kw)
    return row


def test_channels_section_lists_the_sweeps_rows(tmp_path):
    from synth.deep_sweep import CHANNEL_ROWS, command
    from synth.report import SIDE_BY_SIDE_ROW, _channels

    csv_path = str(tmp_path / "synth.csv")
    md_path = str(tmp_path / "synth.md")
    _fake_csv(csv_path)
    rows = read_rows(csv_path)
    # the runner's rows, and the side-by-side top measured before fuzzypi3 became one core
    for design, _t, _f, _d, _n, _r, c in CHANNEL_ROWS + (SIDE_BY_SIDE_ROW,):
        if (design, c) == ("fuzzypi", 4096):
            continue                                    # one row not measured
        extra = {"state_memory": "bram", "ecp5_dp16kd": 3} if c == 1024 else {}
        if c == 1024:
            extra["fmax_ecp5_mhz"] = 150.0
        rows = merge(rows, _channel_row(design, c, 1000 + c if design == "fuzzypi"
                                        else (3000 if c == 1 else 1200), **extra))
    write_rows(csv_path, rows)
    back = read_rows(csv_path)
    assert len(back) == len(rows)                     # channel counts are rows of their own
    # a CSV written before the column existed: one channel per row
    old = str(tmp_path / "old.csv")
    with open(old, "w", newline="") as f:
        f.write("design,arch,N,T,NLUT\ntsfimm,oneshot,8,4,5\n")
    assert [(r["channels"], r["rule_set"]) for r in read_rows(old)] == [(1, "all")]
    assert {r["channels"] for r in back if r["design"] == "tsfimm"} == {1}
    text = write_report(csv_path=csv_path, md_path=md_path)
    section = text[text.index("## Many controllers on one core"):]
    table = [ln for ln in section.splitlines() if re.match(r"\| \d+ \|", ln)]
    specs = sorted((s for s in CHANNEL_ROWS if s[0] == "fuzzypi"), key=lambda s: s[6])
    assert [int(ln.split("|")[1]) for ln in table] == [s[6] for s in specs]
    for ln, spec in zip(table, specs):
        assert f"`python {' '.join(command(*spec)[1:])}`" in ln
    cells = {int(ln.split("|")[1]): [c.strip() for c in ln.strip("|").split("|")]
             for ln in table}
    assert cells[4096][1] == "not measured"
    # computed: C x the C = 1 row (LUT4 1001), and the measured share of it
    assert cells[64][1] == "1,064" and cells[64][11] == f"{64 * 1001:,}"
    assert cells[64][15] == f"{1064 / (64 * 1001):.3g}"
    assert cells[1024][8] == "block RAM" and cells[1][8] == "registers (no state memory)"
    assert "| Fmax MHz | >= 150 | 150 | yes |" in section
    assert "| DP16KD | <= 4 | 3 | yes |" in section
    assert "LUT4(channels 3) / LUT4(side by side) = 0.40 (goal <= 0.45: met)" in section
    # the C > 1 and fuzzypi3 rows are in this section only
    active = text[text.index("## Active-rule TS-FIMM"):text.index("## Table 1")]
    assert "fuzzypi3" not in active and "| 1,064 |" not in active
    assert "| fuzzypi | pipeline | 16 | 10 | fixed | 150 ecp5 |" in active   # C = 1
    # a side-by-side LUT4 that misses the goal
    worse = [_channel_row("fuzzypi3", 1, 2000), _channel_row("fuzzypi3", 3, 1000)]
    assert "= 0.50 (goal <= 0.45: not met)" in "\n".join(_channels(worse))
