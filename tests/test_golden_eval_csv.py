"""``python -m golden eval``: the numpy CSV reader and writer (golden.csv_io), the messages for
spreadsheet CSV (byte-order mark, CRLF, quotes, extra columns) and bad rows with their line
numbers, and the one-line warning when inputs are clamped."""

from fractions import Fraction

import numpy as np
import pytest

from golden import controller_system_plan, paper_controller
from golden.cli import main
from golden.csv_io import CSVError, read_points, write_results
from golden.quantise import to_fixed
from golden.general.reference import ideal_quantiser


def _eval(tmp_path, capsys, data: bytes, *args):
    src = tmp_path / "in.csv"
    src.write_bytes(data)
    code = main(["eval", "--n", "8", "--t", "4", *args, "--in", str(src), "--out", "-"])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_spreadsheet_csv_with_bom_crlf_quotes(tmp_path, capsys):
    code, out, err = _eval(tmp_path, capsys,
                           b'\xef\xbb\xbf"x0","x1"\r\n"0.5","0.25"\r\n\r\n-0.5,0\r\n')
    assert code == 0 and err == ""
    # one rule fires fully at each point (MF centres): VD is the float64 TS-FIM rounded once,
    # the ideal quantiser of golden.general.reference
    want = ideal_quantiser(paper_controller(n=8, t=4),
                           np.array([[128, 64], [-128, 0]]))[:, 0]
    assert out.splitlines() == ["x0_int,x1_int,vd_int,vd", f"128,64,{want[0]},{want[0] / 256!r}",
                                f"-128,0,{want[1]},{want[1] / 256!r}"]


def test_extra_column_is_named_and_columns_found_by_name(tmp_path, capsys):
    code, out, err = _eval(tmp_path, capsys, b"label,x1,x0\na,0.25,0.5\n")
    assert code == 0
    assert out.splitlines()[1].startswith("128,64,")
    assert err.count("\n") == 1 and "column 'label' ignored" in err


@pytest.mark.parametrize("data,message", [
    (b"x0,x1\n0.5,0.5\n\n0.1,nan\n", "line 4: x1 must be a finite number, not 'nan'"),
    (b"x0,x1\n0.5,0.5\n-inf,0\n", "line 3: x0 must be a finite number, not '-inf'"),
    (b"x0,x1\n0.5,abc\n", "line 2: x1 must be a number, not 'abc'"),
    (b"x0,x1\n0.5,0.5\n0.25\n", "line 3: 1 field, the header has 2"),
    (b"x0,x0,x1\n1,2,3\n", "column x0 appears 2 times"),
    (b"\xff\xfex\x000\x00", "must be UTF-8 text"),
    (b"a,b\n1,2\n", "header with columns x0,x1"),
])
def test_bad_rows_name_their_line(tmp_path, capsys, data, message):
    code, out, err = _eval(tmp_path, capsys, data)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and message in err, err


def test_clamped_inputs_are_counted_in_one_warning(tmp_path, capsys):
    code, out, err = _eval(tmp_path, capsys, b"x0,x1\n5.0,0\n-100,1e6\n0.5,1.0\n-1,0.25\n")
    assert code == 0
    assert [r.split(",")[:2] for r in out.splitlines()[1:]] == [
        ["255", "0"], ["-256", "255"], ["128", "255"], ["-256", "64"]]
    assert err.count("\n") == 1
    assert "3 of 8 inputs (x0: 2, x1: 1) were outside [-1, 1]" in err
    assert "clamped to [-1, 0.99609375] ([s9.8])" in err
    # inputs inside [-1, 1] say nothing (1.0 rounds to the largest value by design)
    code, out, err = _eval(tmp_path, capsys, b"x0,x1\n1.0,-1.0\n")
    assert code == 0 and err == ""


@pytest.mark.parametrize("n", [1, 4, 8, 12, 16, 19, 20])
def test_written_vd_is_the_exact_decimal(n):
    rng = np.random.default_rng(n)
    k = np.concatenate([[-(1 << n), -(1 << n) + 1, -1, 0, 1, (1 << n) - 1],
                        rng.integers(-(1 << n), 1 << n, 500)])
    rows = write_results(k, -k, k, n).decode().splitlines()
    assert rows[0] == "x0_int,x1_int,vd_int,vd" and len(rows) == k.size + 1
    for row, v in zip(rows[1:], k.tolist()):
        a, b, c, d = row.split(",")
        assert (int(a), int(b), int(c)) == (v, -v, v)
        assert Fraction(d) == Fraction(v, 1 << n)
        assert "." in d and (not d.endswith("0") or d.endswith(".0")), d
    assert rows[1].split(",")[3] == "-1.0" and rows[4].split(",")[3] == "0.0"


def test_reader_matches_float_parsing_on_repr_text():
    rng = np.random.default_rng(3)
    x = rng.uniform(-1.5, 1.5, (3000, 2))
    text = "x0,x1\n" + "".join(f"{a!r},{b!r}\n" for a, b in x)
    x0, x1 = read_points(text)
    assert np.array_equal(x0, x[:, 0]) and np.array_equal(x1, x[:, 1])
    # half-LSB ties survive the parsing exactly
    x0, _ = read_points("x0,x1\n0.00048828125,0\n-0.00048828125,0\n")
    plan = controller_system_plan(paper_controller(n=10, t=6)).ipm
    assert to_fixed(x0, plan.x).tolist() == [1, 0]


def test_empty_body_and_missing_header():
    x0, x1 = read_points("x0,x1\n")
    assert x0.size == x1.size == 0
    assert write_results(x0.astype(int), x1.astype(int), x0.astype(int), 8) == \
        b"x0_int,x1_int,vd_int,vd\n"
    with pytest.raises(CSVError, match="header with columns x0,x1"):
        read_points("")


def test_two_processes_give_the_same_bytes_and_line_numbers(tmp_path, capsys):
    rng = np.random.default_rng(9)
    x = rng.uniform(-1.2, 1.2, (5001, 2))
    text = "x0,x1\n" + "".join(f"{a!r},{b!r}\n" for a, b in x)
    src = tmp_path / "in.csv"
    src.write_text(text)
    outs = []
    for jobs in ("1", "2", "3"):
        assert main(["eval", "--n", "9", "--t", "5", "--jobs", jobs, "--in", str(src),
                     "--out", "-"]) == 0
        out = capsys.readouterr()
        outs.append((out.out, out.err))
    assert outs[0] == outs[1] == outs[2]
    assert outs[0][1].count("\n") == 1 and "were outside [-1, 1]" in outs[0][1]
    lines = text.splitlines()
    lines[4000] = "0.5,oops"                      # line 4001, in the second half
    src.write_text("\n".join(lines) + "\n")
    assert main(["eval", "--n", "9", "--t", "5", "--jobs", "2", "--in", str(src),
                 "--out", "-"]) == 2
    assert "input CSV line 4001: x1 must be a number, not 'oops'" in capsys.readouterr().err
    assert main(["eval", "--n", "9", "--t", "5", "--jobs", "0", "--in", str(src),
                 "--out", "-"]) == 2
    assert "--jobs must be a positive integer" in capsys.readouterr().err


def test_forked_workers_from_the_command_line(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    rng = np.random.default_rng(11)
    x = rng.uniform(-1, 1, (3000, 2))
    src = tmp_path / "in.csv"
    src.write_text("x0,x1\n" + "".join(f"{a!r},{b!r}\n" for a, b in x))
    outs = [subprocess.run([sys.executable, "-m", "golden", "eval", "--n", "11", "--t", "6",
                            "--jobs", j, "--in", str(src), "--out", "-"], cwd=root,
                           capture_output=True, timeout=300).stdout for j in ("1", "2")]
    assert outs[0] == outs[1] and outs[0].count(b"\n") == 3001
