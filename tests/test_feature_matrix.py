"""The feature matrix (``python -m tb.feature_matrix``) on a small subset, and that it can fail.

Bit-exact: the paper's TS-FIMM, one-shot, flat, both dividers, and its AXI4-Stream top under
back-pressure. Refused in one line: combinations that cannot mean anything whatever the
generator learns (a Fuzzy-PI of a three-input system, ``--rules active`` of a system whose rules
have don't-cares). FAIL: a wrong netlist (a late ``out_valid`` of
:func:`tb.bulk.netlists.wrapped`; a flipped LSB in the AXI4-Stream shell), an exception that is
not a one-line refusal, a refusal of two lines, and the command's exit status.
"""

import pytest

import hdl_gen.generate
import tb.feature_matrix as fm
from tb.bulk.netlists import wrapped

SAMPLES = 1000

# a refused design leaves components unused; amaranth says so when they are collected
pytestmark = pytest.mark.filterwarnings("ignore::amaranth.hdl.UnusedElaboratable")


def _combo(system="paper", arch="oneshot", divider="fixed", rules="all", interface="flat",
           design="tsfimm"):
    return fm.Combination(system, arch, divider, rules, interface, design)


def test_the_matrix_has_every_combination():
    combos = fm.combinations()
    assert len(combos) == 4 * 3 * 2 * 2 * 2 * 3 == len(set(combos))
    assert fm.combinations(system=("ctl2",), design=("fuzzypi",), arch=("oneshot",)) == [
        _combo("ctl2", divider=d, rules=r, interface=i, design="fuzzypi")
        for d in fm.DIVIDERS for r in fm.RULES for i in fm.INTERFACES]
    with pytest.raises(ValueError, match="system must be among"):
        fm.combinations(system=("nope",))
    assert _combo(arch="pipeline --fmax 100 --target ecp5").command == (
        "python -m hdl_gen generate --design tsfimm --arch pipeline --fmax 100 --target ecp5 "
        "--n 8 --t 4 --divider fixed --rules all --interface flat")


def test_paper_oneshot_flat_is_bit_exact_with_both_dividers():
    combos = [_combo(divider=d) for d in fm.DIVIDERS]
    out = fm.run_matrix(combos, samples=SAMPLES)
    for combo in combos:
        o = out[combo]
        assert o.status == "bit-exact", (combo, o)
        assert o.samples == SAMPLES and o.latency == 1
        assert o.cell == f"bit-exact ({SAMPLES:,} samples, 0 mismatches, latency 1)"
    assert out[combos[0]].key != out[combos[1]].key


@pytest.mark.parametrize("combo, word", [
    (_combo("prod3x2", design="fuzzypi"), "two inputs"),
    (_combo("smooth3", design="fuzzypi3"), "two inputs"),
    (_combo("smooth3", rules="active"), "active"),
])
def test_meaningless_combinations_are_refused_in_one_line(combo, word):
    gen, kwargs, outcome = fm.generate(combo)
    assert gen is None and outcome.status == "refused", outcome
    assert outcome.text and "\n" not in outcome.text and word in outcome.text
    assert outcome.cell == f"refused: {outcome.text}"


def test_a_refusal_is_one_line_raised_by_the_project():
    try:
        hdl_gen.generate.build("tsfimm", arch="sideways", n=8, t=4)
    except ValueError as exc:
        real = exc
    assert fm._refusal(real) == str(real) and "arch" in str(real)
    real.args = ("arch must be oneshot\nor pipeline",)
    assert fm._refusal(real) is None
    real.args = ("",)
    assert fm._refusal(real) is None
    assert fm._refusal(KeyError("arch")) is None


def _fake_build(exc):
    def build(**kwargs):
        raise exc
    return build


@pytest.mark.parametrize("exc, what", [
    (KeyError("stages"), "KeyError"),
    (ValueError("first line\nsecond line"), "ValueError"),
    (ValueError("one line, but not raised by the project's code"), "ValueError"),
])
def test_anything_but_a_one_line_refusal_is_a_failure(monkeypatch, exc, what):
    monkeypatch.setattr(hdl_gen.generate, "build", _fake_build(exc))
    gen, _, outcome = fm.generate(_combo())
    assert gen is None and outcome.status == "FAIL" and outcome.text.startswith(what), outcome
    assert "\n" not in outcome.cell


def test_a_wrong_flat_netlist_fails():
    gen, kwargs, outcome = fm.generate(_combo())
    assert outcome is None
    bad = wrapped(gen.verilog, gen.meta, top="fm_late_valid", fault="late_valid")
    o = fm.check_flat(gen, kwargs, samples=SAMPLES, seed=3, verilog=bad, top="fm_late_valid")
    assert o.status == "FAIL" and "mismatching cycles" in o.text, o


def test_axis_is_checked_under_backpressure_and_can_fail():
    gen, kwargs, outcome = fm.generate(_combo(interface="axis"))
    assert outcome is None and "axis" in gen.meta
    good = fm.check_axis(gen, kwargs, samples=SAMPLES, seed=3)
    assert good.status == "bit-exact" and good.samples == SAMPLES, good
    assert good.latency == gen.meta["latency"] and good.stalls > 0
    bad = fm.check_axis(gen, kwargs, samples=SAMPLES, seed=3, fault="flip_lsb")
    assert bad.status == "FAIL" and f"{SAMPLES} of {SAMPLES} results differ" in bad.text, bad


def test_the_command_writes_the_report_and_exits_1_on_a_failure(tmp_path, monkeypatch):
    report = tmp_path / "m.md"
    only = ["--systems", "prod3x2", "--archs", "oneshot", "--dividers", "fixed", "--rules",
            "all", "--designs", "fuzzypi,fuzzypi3"]
    assert fm.main(only + ["--report", str(report)]) == 0
    text = report.read_text()
    assert "4 combinations: **0 bit-exact, 4 refused, 0 FAIL**" in text
    assert "| prod3x2 | oneshot | fixed | all | axis | fuzzypi3 | none | refused: " in text
    assert "- commit: `" in text and "- tools: Python " in text
    monkeypatch.setattr(hdl_gen.generate, "build", _fake_build(KeyError("x")))
    assert fm.main(only + ["--report", str(report)]) == 1
    assert "**0 bit-exact, 0 refused, 4 FAIL**" in report.read_text()
    assert fm.main(["--systems", "nope"]) == 2
    assert fm.main(["--samples", "1"]) == 2


def test_the_retunable_part_of_the_matrix():
    """TUNABLE_GRID: --tunable consequents and all on every system, interface and design
    (48 combinations); their commands give --tunable, the main grid's do not."""
    combos = fm.combinations(retunable=True)
    assert len(combos) == 4 * 2 * 3 * 2 == len(set(combos))
    assert {c.tunable for c in combos} == {"consequents", "all"}
    assert all(c.command.endswith(f"--tunable {c.tunable}") for c in combos)
    assert all(c.tunable == "none" and "--tunable" not in c.command
               for c in fm.combinations())
    assert fm.combinations(retunable=True, arch=("oneshot",)) == []
