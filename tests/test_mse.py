"""The MSE test of paper §6.1 / docs/spec.md §4 (golden.mse) and its reports."""

import csv

import numpy as np
import pytest

from golden import controller_system_plan, paper_controller
from golden.mse import (CSV_COLUMNS, RATIO_LIMIT, TABLE_N, TABLE_T, grid, mse_point, mse_table,
                        paper_dir, read_paper_mse, write_reports)
from golden.general.convert import controller_plan
from golden.general.reference import evaluate_float, ideal_quantiser
from golden.general.model import evaluate_pair


def test_grid_is_the_papers():
    x0, x1 = grid()
    assert x0.shape == x1.shape == (100, 100)
    assert x0[0, 0] == -1.0 and x0[-1, 0] == 1.0 and np.all(x0[:, 0] == x0[:, 7])
    assert np.all(x1[0] == np.linspace(-1, 1, 100))


def test_mse_point_by_its_definition():
    spec = paper_controller(n=8, t=4)
    r = mse_point(spec)
    # recompute the definition here: inputs rounded half up to [s9.8], 1.0 saturates at 255
    g = np.linspace(-1, 1, 100)
    k = np.clip(np.floor(g * 256 + 0.5), -256, 255).astype(np.int64)
    assert k[-1] == 255 and k[0] == -256
    x0i, x1i = np.meshgrid(k, k, indexing="ij")
    x0, x1 = np.meshgrid(g, g, indexing="ij")
    vd = evaluate_pair(controller_plan(spec), x0i, x1i, divider="binary32") / 256
    system = spec
    v_ref = evaluate_float(system, np.column_stack([x0.ravel(), x1.ravel()]))[:, 0] \
        .reshape(x0.shape)
    assert r["mse"] == pytest.approx(np.mean((v_ref - vd) ** 2), rel=1e-12)
    vq = ideal_quantiser(system, np.column_stack([x0i.ravel(), x1i.ravel()]))[:, 0] \
        .reshape(x0.shape) / 256
    assert r["ideal_mse"] == pytest.approx(np.mean((v_ref - vq) ** 2), rel=1e-12)
    assert r["ratio"] == pytest.approx(r["mse"] / r["ideal_mse"])
    assert r["points"] == 10000 and (r["n"], r["t"]) == (8, 4)
    # the error is dominated by quantisation: between LSB^2/12 and a few LSB^2
    assert 2.0**-16 / 12 < r["mse"] < 4 * 2.0**-16


@pytest.mark.parametrize("n", TABLE_N)
def test_acceptance_ratio_at_every_table_point(n):
    for t in TABLE_T:
        r = mse_point(paper_controller(n=n, t=t))
        assert r["ratio"] <= RATIO_LIMIT, (n, t, r)
        assert r["max_lsb_from_ideal"] <= 1


def test_paper_mse_read_from_csv(tmp_path, monkeypatch):
    (tmp_path / "paper_mse.csv").write_text("N,MSE_vs_float64\n8,1.5e-6\n10,2.5e-7\n")
    monkeypatch.setenv("PAPER_DIR", str(tmp_path))
    assert paper_dir() == tmp_path
    assert read_paper_mse() == {8: 1.5e-6, 10: 2.5e-7}
    rows = mse_table(ns=(8, 12), ts=(4,))
    assert [r["paper_mse"] for r in rows] == [1.5e-6, None]


def test_paper_mse_errors(tmp_path, monkeypatch):
    monkeypatch.setenv("PAPER_DIR", str(tmp_path / "missing"))
    with pytest.raises(FileNotFoundError, match="PAPER_DIR"):
        read_paper_mse()
    (tmp_path / "paper_mse.csv").write_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match="MSE_vs_float64"):
        read_paper_mse(tmp_path)


def test_default_paper_dir_is_the_package_data(monkeypatch):
    monkeypatch.delenv("PAPER_DIR", raising=False)
    d = paper_dir()
    assert d.parts[-2:] == ("golden", "data")
    assert (d / "paper_mse.csv").is_file()
    # the paper's figures (§6.1), as the kept table states them
    assert read_paper_mse() == {8: 2.4e-6, 10: 1.3e-7, 12: 7.2e-9, 14: 4.9e-10, 16: 2.7e-11}


def test_write_reports(tmp_path, monkeypatch):
    (tmp_path / "paper").mkdir()
    (tmp_path / "paper" / "paper_mse.csv").write_text("N,MSE_vs_float64\n8,2.4e-6\n")
    monkeypatch.setenv("PAPER_DIR", str(tmp_path / "paper"))
    out = tmp_path / "reports"
    rows = write_reports(out, ns=(8,), ts=(4, 6))
    assert len(rows) == 2
    with open(out / "mse.csv") as fh:
        table = list(csv.DictReader(fh))
    assert tuple(table[0]) == CSV_COLUMNS
    assert [(r["N"], r["T"]) for r in table] == [("8", "4"), ("8", "6")]
    assert float(table[0]["paper_mse"]) == 2.4e-6
    assert float(table[0]["ratio"]) <= RATIO_LIMIT
    md = (out / "mse.md").read_text()
    assert "| 8 | 4 |" in md and "2.40e-06" in md and str(tmp_path) not in md
    png = (out / "surface_n8_t4.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    # deterministic output
    first = {p.name: p.read_bytes() for p in out.iterdir()}
    write_reports(out, ns=(8,), ts=(4, 6))
    assert {p.name: p.read_bytes() for p in out.iterdir()} == first


def test_mse_point_rejects_non_spec():
    with pytest.raises(TypeError, match="two-input FuzzySystem"):
        mse_point(controller_system_plan(paper_controller()))


def test_mse_point_is_mse_system_of_the_paper_system():
    """The paper-table row and golden.general.mse.mse_system of the same system agree: one MSE
    computation, the v1 file and its v2 twin (specs/paper_v2.toml) alike."""
    from pathlib import Path

    from golden.general.mse import mse_system
    from golden.general.spec_toml import load_system

    v2 = load_system(Path(__file__).resolve().parents[1] / "specs" / "paper_v2.toml", n=10, t=6)
    row = mse_point(v2, divider="fixed")
    o = mse_system(v2, divider="fixed")["outputs"][0]
    assert [row[k] for k in ("mse", "ideal_mse", "ratio")] == \
        [o[k] for k in ("mse", "ideal_mse", "ratio")]
    assert row == {**mse_point(paper_controller(n=10, t=6), divider="fixed")}
