"""pytest launcher of the retunable-core bench (:mod:`tb.tunable.cocotb_tunable`) on Icarus.

A core generated from controller A with ``--tunable consequents`` (or ``all``: B's breakpoints
and slopes, or its smooth MFs' table samples, moved too) streams a sample in every
cycle while a cocotbext-axi master loads controller B (:func:`tb.tunable.variant`, the same
structure) and commits; every output must equal golden A up to the commit's B-handshake edge
and golden B after it. The mutant that reads the active bank for every sample (also those in
flight at the switch, ``hdl_gen.tunable.SELECTS``) must fail the same bench.
"""

import pytest

from golden.general.convert import load_controller
from hdl_gen.generate import build as hdl_build
from tb.launch import REPO_ROOT, SIM_BUILD, Design, build, run
from tb.tunable import dump, make_case, smooth_system, variant

MODULE = "tb.tunable.cocotb_tunable"

#: case -> (generator keywords, samples, start cycle of the image)
CASES = {
    "paper_p": (dict(arch="pipeline", n=8, t=4), 1500, 15),
    "paper_p100ecp5": (dict(arch="pipeline", n=8, t=4, fmax=100.0, target="ecp5"), 1500, 15),
    "paper_active_p": (dict(arch="pipeline", n=8, t=4, rules="active"), 1500, 15),
    "two_outputs_fine": (dict(spec=str(REPO_ROOT / "specs/two_outputs.toml"), n=6, t=4,
                              stages=("in", "mfm_1", "mfm", "om_1", "om", "wm_in", "wm", "t1",
                                      "sum", "d3", "out")), 300, 10),
    # --tunable all: B's breakpoints (and slopes) moved too
    "paper_p_all": (dict(arch="pipeline", n=8, t=4, tunable="all"), 1500, 15),
    "paper_active_p_all": (dict(arch="pipeline", n=8, t=4, rules="active", tunable="all"),
                           1500, 15),
    "paper_p100ecp5_all": (dict(arch="pipeline", n=8, t=4, fmax=100.0, target="ecp5",
                                tunable="all"), 1500, 15),
    "two_outputs_fine_all": (dict(spec=str(REPO_ROOT / "specs/two_outputs.toml"), n=6, t=4,
                                  stages=("in", "mfm_1", "mfm_2", "mfm", "om_1", "om", "wm_in",
                                          "wm", "t1", "sum", "d3", "out"), tunable="all"),
                             300, 10),
    # vertical edges (trap (0, 0, 2, 4)): B moves them, still vertical
    "sparse_3in_all": (dict(spec=str(REPO_ROOT / "specs/sparse_3in.toml"), n=8, t=5,
                            stages=("in", "mfm", "om", "wm", "sum", "out"), tunable="all"),
                       900, 10),
    # smooth MFs (gauss, gbell, sig, z, psig beside a tri): B's tables' samples are other
    # fields' values; cuts inside the table lanes (the sample multiplexers, D, D·r)
    "smooth_2in_all": (dict(spec=smooth_system(), stages=("in", "mfm_1", "mfm_2", "mfm_3",
                                                          "mfm", "om", "wm", "sum", "out"),
                            tunable="all"), 2000, 10),
    # a Fuzzy-PI: its TS-FIM retunable, the IPM's cuts before it (the switch point is the
    # controller's acceptance edge), its state carried across the switch
    "fuzzypi_paper_ipm": (dict(design="fuzzypi", n=8, t=4, divider="fixed",
                               stages=("ipm_e", "ipm_p", "in", "mfm", "om", "sum", "out")),
                          1200, 15),
    "fuzzypi_general_all": (dict(design="fuzzypi", spec=str(REPO_ROOT / "specs/pi_general.toml"),
                                 arch="pipeline", tunable="all"), 1200, 15),
    # --tunable all: kp, ki, vmin, vmax are fields too; with IPM cuts around the gains'
    # multipliers, the IM reading the limits latency - 1 edges after acceptance
    "fuzzypi_general_all_ipm": (dict(design="fuzzypi",
                                     spec=str(REPO_ROOT / "specs/pi_general.toml"),
                                     stages=("ipm_y", "ipm_e", "ipm_m1", "ipm_p", "in", "mfm",
                                             "om", "sum", "out"), tunable="all"), 1200, 15),
    # placed for 100 MHz on ECP5: the gains' products in 17-bit tiles, the IM's limits folded
    # into U
    "fuzzypi_paper_all_p100ecp5": (dict(design="fuzzypi", n=8, t=4, divider="fixed",
                                        arch="pipeline", fmax=100.0, target="ecp5",
                                        tunable="all"), 1200, 15),
    # one-shot: the TS-FIM reads the bank in the cycle the controller takes the sample
    "fuzzypi_os": (dict(design="fuzzypi", arch="oneshot", n=8, t=4), 1500, 15),
    "fuzzypi_os_all": (dict(design="fuzzypi", arch="oneshot", n=8, t=4, divider="fixed",
                            tunable="all"), 1500, 15),
    # a channel core: four controllers (their own limits) on one retunable TS-FIM
    "channels_pi_all": (dict(design="fuzzypi", spec=str(REPO_ROOT / "specs/pi_channels.toml"),
                             arch="pipeline", tunable="all"), 1200, 15),
    # AXI4-Stream tops (the bench's commit_mid_stream_axis, m_axis_tready random)
    "axis_paper_p": (dict(arch="pipeline", n=8, t=4, interface="axis"), 1500, 15),
    "axis_fuzzypi_general_all": (dict(design="fuzzypi", spec=str(REPO_ROOT / "specs/pi_general.toml"),
                                      arch="pipeline", tunable="all", interface="axis"),
                                 1200, 15),
}


def _bench(case, *, select="bank", monkeypatch=None, samples=None, testcase=None, seed=11):
    kw, default, start = CASES[case]
    kw = dict(kw)
    kind = kw.pop("tunable", "consequents")
    design = kw.pop("design", "tsfimm")
    samples = samples or default
    name = f"tun_{case}" + ("" if select == "bank" else f"_{select}") \
        + ("" if seed == 11 else f"_b{seed}")
    if select in ("active_mf", "active_samples"):
        # the mutant that reads the active bank for the MF fields alone (breakpoints and
        # slopes, tables' samples: i<i>_m<j>_*), the consequents and weights as the contract says
        from hdl_gen import tunable as tun

        get = tun.Params.get

        import re

        # active_samples: the tables' samples alone (i<i>_m<j>_s<q>)
        mine = (re.compile(r"i\d+_m\d+_s\d+$") if select == "active_samples"
                else re.compile(r"i"))

        def mf_active(self, field):
            if mine.match(field):
                return getattr(self.bank, f"active_{field}")
            return get(self, field)

        monkeypatch.setattr(tun.Params, "get", mf_active)
    elif select not in ("bank", "bank_bit", "im_limits", "pi_gains"):
        from hdl_gen import tunable

        init = tunable.Params.__init__

        def forced(self, bank, _select="bank", delay=0):
            init(self, bank, select, delay)

        monkeypatch.setattr(tunable.Params, "__init__", forced)
    gen = hdl_build(design, tunable=kind, name=name, **kw)
    system_a = load_controller(kw.get("spec"), n=kw.get("n"), t=kw.get("t")).system
    system_b = variant(system_a, seed, mfs=kind == "all", ordered=kw.get("rules") == "active",
                       limits=int(gen.meta.get("channels", 1)) == 1)
    build_dir = SIM_BUILD / f"tunable_{name}_icarus"
    handle = build(Design(gen.name, gen.simulation_verilog, gen.meta), sim="icarus",
                   build_dir=build_dir)
    data = make_case(gen.meta, system_a, system_b, samples=samples, seed=5)
    # B computes other outputs than A (a controller's R often sits at a limit for both)
    assert data["differ"] > samples // (8 if design == "fuzzypi" else 2), data["differ"]
    path = build_dir / "case.json"
    dump(data, path)
    return run(handle, test_module=MODULE, env={"TB_TUNABLE_CASE": path,
                                                "TB_TUNABLE_START": start},
               check=select == "bank", quiet=select != "bank",
               testcase=testcase or ("commit_mid_stream_axis" if kw.get("interface") == "axis"
                                     else "commit_mid_stream"))


#: the deepest cores (placed for 100 MHz, or the active machine with --tunable all), the
#: slowest cases of the bench, and the cases that a CI case with more options covers
#: (two_outputs_fine by its --tunable all twin, the Fuzzy-PI ones by fuzzypi_general_all_ipm
#: and fuzzypi_os_all, axis_paper_p by axis_fuzzypi_general_all): marked slow (``pytest -m
#: slow tb/tunable``), not in CI's subset
SLOW_CASES = {"paper_p100ecp5", "paper_p100ecp5_all", "paper_active_p_all", "two_outputs_fine",
              "fuzzypi_paper_ipm", "fuzzypi_os", "fuzzypi_paper_all_p100ecp5", "axis_paper_p"}


@pytest.mark.parametrize("case", [pytest.param(c, marks=pytest.mark.slow) if c in SLOW_CASES
                                  else c for c in sorted(CASES)])
def test_commit_mid_stream(case):
    result = _bench(case)
    (s,) = result.summaries
    assert s["mismatches"] == 0 and s["old"] > 0 and s["new"] > 0, s
    if case.startswith("axis_"):
        # the output's back-pressure held s_axis_tready low at times, and samples were in
        # the core at the switch
        assert s["cycles_without_acceptance"] > 50 and s["in_flight"] >= 3, s
        print(f"{case}: {s}; run {result.seconds:.1f} s")
        return
    # the samples in flight at the switch (accepted in its last latency - 1 edges) were
    # checked against A (a one-shot core of latency 1 has none)
    assert s["latency"] > 1 or case.startswith("fuzzypi_os"), s
    assert s["in_flight"] == s["latency"] - 1, s
    print(f"{case}: {s}; run {result.seconds:.1f} s")


@pytest.mark.parametrize("case", ["paper_p", "two_outputs_fine"])
def test_reset_then_second_commit(case):
    """B committed, the stream drained and rst pulsed (the banks keep B), A's image committed:
    each sample equals the controller in force at its acceptance edge."""
    result = _bench(case, samples=2 * CASES[case][1] + 200, testcase="reset_then_second_commit")
    (s,) = result.summaries
    assert s["mismatches"] == 0 and s["b_after_reset"] > 0 and s["a_again"] > 0, s
    print(f"{case}: {s}; run {result.seconds:.1f} s")


@pytest.mark.parametrize("case", ["paper_p", pytest.param("axis_paper_p",
                                                          marks=pytest.mark.slow)])
def test_mutant_active_for_samples_in_flight_fails(monkeypatch, case):
    """The core that reads the active bank for every sample (not previous_* for those in
    flight across the switch) must fail, on flat ports and behind AXI4-Stream: its in-flight
    samples mix A's and B's parameters."""
    result = _bench(case, select="active", monkeypatch=monkeypatch)
    assert result.tests and all(v and "mismatching samples" in v
                                for v in result.tests.values()), result.tests


@pytest.mark.parametrize("case,select", [("paper_p_all", "active_mf"),
                                         pytest.param("smooth_2in_all", "active_samples",
                                                      marks=pytest.mark.slow)])
def test_mutant_active_mf_fields_fails(monkeypatch, case, select):
    """--tunable all: the core that reads the active bank for its breakpoints and slopes, or
    for its tables' samples alone (the MFM stage of the samples in flight at the switch),
    must fail."""
    result = _bench(case, select=select, monkeypatch=monkeypatch)
    assert result.tests and all(v and "mismatching samples" in v
                                for v in result.tests.values()), result.tests


@pytest.mark.parametrize("case", [pytest.param("fuzzypi_paper_ipm", marks=pytest.mark.slow),
                                  "channels_pi_all", "fuzzypi_general_all_ipm"])
def test_mutant_bank_bit_at_the_tsfim_fails(monkeypatch, case):
    """A Fuzzy-PI with IPM cuts (a channel core: with its input registers) whose TS-FIM takes
    the bank bit when the sample reaches it, not as it was when the controller accepted the
    sample (``Params.sample_bit``): the samples accepted in the edges between the two before
    the switch get B's parameters, and the bench must fail."""
    from hdl_gen import tunable

    monkeypatch.setattr(tunable.Params, "sample_bit", lambda self, m, *a, **k: self.bank.bank)
    result = _bench(case, select="bank_bit", monkeypatch=monkeypatch)
    assert result.tests and all(v and "mismatching samples" in v
                                for v in result.tests.values()), result.tests


def test_mutant_pi_limits_of_the_current_bank_fail(monkeypatch):
    """--tunable all on a Fuzzy-PI: the IM that reads the limit fields of the bank as it is
    when the sample reaches the IM (not as it was at the controller's acceptance) must fail:
    the samples in flight at the switch get B's vmin, vmax."""
    from hdl_gen.fuzzypi import ControllerParts

    pi_params = ControllerParts._pi_params
    monkeypatch.setattr(ControllerParts, "_pi_params", lambda self, m, edges: pi_params(self, m, 0))
    result = _bench("fuzzypi_general_all_ipm", select="im_limits", monkeypatch=monkeypatch)
    assert result.tests and all(v and "mismatching samples" in v
                                for v in result.tests.values()), result.tests


def test_mutant_pi_gains_of_a_later_bank_fail(monkeypatch):
    """--tunable all on a Fuzzy-PI: the IPM that reads its gain fields from the bank as it is
    when the sample reaches its products (the two cuts ipm_y, ipm_e after the acceptance),
    not at the acceptance, must fail: the two samples accepted after the switch get A's kp,
    ki. B is drawn with gains 0.58 and 1.37 times A's (seed 36; the default B's are within
    13 % of A's, and the switch hides them). The same B passes on the core as built."""
    from hdl_gen.fuzzypi import ControllerParts
    from hdl_gen.tunable import Params

    (s,) = _bench("fuzzypi_general_all_ipm", seed=36).summaries
    assert s["mismatches"] == 0 and s["old"] > 0 and s["new"] > 0, s

    def late_gains(self, m, im_edges):
        params = Params(self._tsfimm.regbank, self._tsfimm.params.select)
        params.bit = params.sample_bit(m, edges=2, name="bank_gain")
        m.d.comb += [self._ipm.kp.eq(params.get("pi_kp")), self._ipm.ki.eq(params.get("pi_ki"))]
        params.bit = params.sample_bit(m, edges=im_edges, name="bank_im")
        m.d.comb += [self._im.vmin.eq(params.get("pi_vmin")),
                     self._im.vmax.eq(params.get("pi_vmax"))]

    monkeypatch.setattr(ControllerParts, "_pi_params", late_gains)
    result = _bench("fuzzypi_general_all_ipm", select="pi_gains", monkeypatch=monkeypatch,
                    seed=36)
    assert result.tests and all(v and "mismatching samples" in v
                                for v in result.tests.values()), result.tests


def test_general_bench_on_a_retunable_core(capsys):
    """``make sim TUNABLE=consequents``: the TS-FIM bench (tb.cocotb_tsfimm) accepts the
    AXI4-Lite ports of a retunable core, ties them idle, and the untouched core passes it
    against the golden model of the spec."""
    from tb import simulate
    from tb.cocotb_tsfimm import COCOTB_TESTS

    assert simulate.main(["--design", "tsfimm", "--spec", str(REPO_ROOT / "specs/approx_1in.toml"),
                          "--tunable", "consequents", "--arch", "pipeline", "--sim", "icarus",
                          "--random", "200", "--short", "150"]) == 0
    (line,) = capsys.readouterr().out.strip().splitlines()
    assert "_tc (icarus)" in line and f"{COCOTB_TESTS} cocotb tests passed" in line, line
    assert ", 0 mismatches" in line, line
