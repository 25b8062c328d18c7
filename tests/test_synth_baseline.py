"""Baseline checker: tolerance per metric."""

import pytest

from synth.baseline import baseline_name, check, make_baseline

__all__ = []


def _result(**kw):
    r = {"target": "xc6v", "top": "t", "design": "tsfimm", "arch": "oneshot", "N": 8, "T": 4,
         "NR": 100, "NLUT": 1000, "NMULT": 49, "CARRY4": 200, "v6_estimate_mhz": 10.0,
         "tool": "Yosys x"}
    r.update(kw)
    return r


def test_name_from_configuration_and_target():
    assert baseline_name(_result()) == "tsfimm_oneshot_n8_t4_xc6v.json"
    assert baseline_name({"target": "ecp5", "top": "foo"}) == "foo_ecp5.json"


def test_identical_result_passes():
    base = make_baseline(_result())
    assert check(_result(), base)["ok"]


@pytest.mark.parametrize("metric, value, ok", [
    ("NLUT", 1050, True),      # 5 % allowed
    ("NLUT", 1051, False),
    ("NLUT", 949, False),
    ("NMULT", 50, False),      # exact
    ("NR", 102, True),         # 2 % allowed
    ("NR", 103, False),
    ("v6_estimate_mhz", 10.49, True),
    ("v6_estimate_mhz", 9.4, False),
])
def test_tolerance_per_metric(metric, value, ok):
    base = make_baseline(_result())
    rep = check(_result(**{metric: value}), base)
    assert rep["ok"] is ok
    assert rep["metrics"][metric]["ok"] is ok


def test_missing_metric_fails():
    base = make_baseline(_result())
    r = _result()
    del r["CARRY4"]
    rep = check(r, base)
    assert not rep["ok"] and rep["metrics"]["CARRY4"]["error"] == "missing"


def test_target_mismatch_is_an_error():
    base = make_baseline(_result())
    with pytest.raises(ValueError, match="target"):
        check(_result(target="ecp5"), base)


def test_make_baseline_needs_every_metric():
    r = _result()
    del r["NR"]
    with pytest.raises(ValueError, match="NR"):
        make_baseline(r)


def test_baselines_from_a_sweep_csv(tmp_path):
    from synth.baseline import results_from_csv
    from synth.results_csv import write_rows
    path = str(tmp_path / "s.csv")
    write_rows(path, [
        {"design": "tsfimm", "arch": "oneshot", "N": 8, "T": 10, "NR": 10, "NLUT": 2947,
         "NMULT": 49, "CARRY4": 329, "v6_estimate_mhz": 12.05, "fmax_ecp5_mhz": 3.2,
         "ecp5_ff": 10, "ecp5_lut4": 9000, "ecp5_mult18": 49, "xc6v_tool": "Yosys x"},
        {"design": "tsfimm", "arch": "pipeline", "N": 8, "T": 10, "NR": 400, "NLUT": 2900,
         "NMULT": 49, "CARRY4": 330, "v6_estimate_mhz": 13.0},
    ])
    rs = results_from_csv(path)
    assert sorted(baseline_name(r) for r in rs) == [
        "tsfimm_oneshot_n8_t10_ecp5.json", "tsfimm_oneshot_n8_t10_xc6v.json",
        "tsfimm_pipeline_n8_t10_xc6v.json"]
    ecp5 = next(r for r in rs if r["target"] == "ecp5")
    base = make_baseline(ecp5)
    assert base["metrics"]["fmax_mhz"] == {"value": 3.2, "rel_tol": 0.10}
    assert check(dict(ecp5, fmax_mhz=3.5), base)["ok"]
    assert not check(dict(ecp5, fmax_mhz=3.6), base)["ok"]
