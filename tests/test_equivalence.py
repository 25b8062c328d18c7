"""tb.equivalence finds a one-LSB difference and calls identical files equal (N = 4).

The mutant flips the least significant bit of the registered output ``vd`` of the one-shot
TS-FIMM for exactly one input pair (x0 = 3, x1 = -7): the exhaustive stream must show exactly
that one mismatching cycle, the miter a counterexample; the unmodified file against a copy of
itself must be equal in both modes.
"""

import re

import pytest

from hdl_gen.generate import build
from tb import equivalence as eq


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("equiv")
    gen = build("tsfimm", "oneshot", n=4, t=4, name="eqv_os_n4")
    (d / "old.v").write_text(gen.verilog)
    (d / "same.v").write_text(gen.verilog)
    # vd <= \$k ;  ->  vd <= \$k  ^ (x0 == 3 && x1 == -7 ? 1 : 0);  (5-bit two's complement)
    text, count = re.subn(r"(\n\s*vd <= )(\\\S+ )(;)",
                          r"\1\2 ^ ((x0 == 5'h03 && x1 == 5'h19) ? 5'h01 : 5'h00)\3",
                          gen.verilog, count=1)
    assert count == 1
    (d / "mutant.v").write_text(text)
    return d


def test_identical_files_are_equal(files):
    old = eq.parse_top(files / "old.v")
    same = eq.parse_top(files / "same.v")
    assert eq.compatible(old, same) == []
    sims = eq.simulate(old, same, random=20_000)
    assert [s.samples for s in sims] == [1024, 20_000]
    assert all(s.mismatches == 0 and s.old_latency == s.new_latency == 1 for s in sims)
    assert eq.formal(old, same, timeout=300).status == "EQUAL"


def test_one_lsb_mutant_is_found(files):
    old = eq.parse_top(files / "old.v")
    mut = eq.parse_top(files / "mutant.v")
    exhaustive, = eq.simulate(old, mut, random=0)
    assert exhaustive.samples == 1024
    assert exhaustive.mismatches == 1
    first = exhaustive.first[0]
    assert (first["inputs"]["x0"], first["inputs"]["x1"]) == (3, -7)
    assert first["old"]["vd"] ^ first["new"]["vd"] == 1
    assert not exhaustive.equal
    proof = eq.formal(old, mut, timeout=300)
    assert proof.status == "DIFFERENT", proof.detail
    assert "x0=3" in proof.detail and "x1=-7" in proof.detail


def test_cli_exit_status(files, capsys):
    assert eq.main([str(files / "old.v"), str(files / "mutant.v"), "--exhaustive",
                    "--random", "0"]) == 1
    assert "NOT EQUAL" in capsys.readouterr().out
    assert eq.main([str(files / "old.v"), str(files / "nothing.v")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no such Verilog file" in err[0]
    with pytest.raises(SystemExit) as exc:
        eq.main([str(files / "old.v"), str(files / "same.v"), "--depth", "0"])
    assert exc.value.code == 2
    assert "--depth must be an integer >= 1" in capsys.readouterr().err
