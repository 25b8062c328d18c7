"""CI share of the differential fuzzing (:mod:`tb.fuzz`): a few random seeds on Verilator.

``FUZZ_SPECS`` (default 2) seeds from ``FUZZ_SEED`` (default 1000); ``make fuzz`` runs many
more. Besides: what the draw covers over many seeds (no simulation), that a seed reproduces
its case, and that a design one LSB off fails the same run.
"""

import os

import pytest

from tb.fuzz.campaign import DEFAULT_SEED, MIN_RANDOM, SOURCES, fuzz_case, run_case

__all__ = ["test_random_case_matches_golden", "test_draw_covers_every_option",
           "test_a_seed_reproduces_its_case", "test_a_design_one_lsb_off_fails"]

_FIRST = int(os.environ.get("FUZZ_SEED", str(DEFAULT_SEED)))
_SEEDS = range(_FIRST, _FIRST + int(os.environ.get("FUZZ_SPECS", "2")))


@pytest.mark.parametrize("seed", _SEEDS)
def test_random_case_matches_golden(seed):
    rec = run_case(seed)
    assert rec["ok"], f"fuzz seed {seed} ({rec['describe']}): " \
                      f"{rec['error'] or 'no sample compared'}"
    assert rec["mismatches"] == 0 and rec["checked_valid"] >= MIN_RANDOM


def test_draw_covers_every_option():
    """Over 200 seeds the draw reaches every source, both architectures, random cuts,
    placements on every target, both dividers, wtsum, the active rule set, smooth MFs of
    several kinds, several outputs and every k."""
    from golden.general.system import SMOOTH_KINDS
    from hdl_gen.timing import TARGETS

    cases = [fuzz_case(s) for s in range(_FIRST, _FIRST + 200)]
    assert {c.source for c in cases} == set(SOURCES)
    assert {c.arch for c in cases} == {"oneshot", "pipeline"}
    assert any(c.stages for c in cases)
    assert {c.target for c in cases if c.fmax is not None} == set(TARGETS)
    assert {c.divider for c in cases} == {None, "binary32", "fixed"}
    assert all((c.divider is None) == (c.system.defuzz == "wtsum") for c in cases)
    assert any(c.rules == "active" and c.source == "general" for c in cases)
    assert any(c.rules == "active" and c.arch == "pipeline" for c in cases)
    kinds = {m.kind for c in cases for i in c.system.inputs for m in i.mfs}
    assert len(kinds & set(SMOOTH_KINDS)) >= 6, kinds
    assert {len(c.system.outputs) for c in cases} == {1, 2, 3}
    assert {c.system.k for c in cases} == {1, 2, 3, 4}
    # never an option the machine refuses: the stages are cuts of the machine, the active
    # rule set only where its precondition holds, binary32 only where it can divide
    assert all(c.stages is None or c.stages[-1] == "out" for c in cases)


def test_a_seed_reproduces_its_case():
    for seed in (_FIRST, _FIRST + 17, 7):
        a, b = fuzz_case(seed), fuzz_case(seed)
        assert (a.spec_text(), a.arch, a.options) == (b.spec_text(), b.arch, b.options)
    assert fuzz_case(_FIRST).spec_text() != fuzz_case(_FIRST + 1).spec_text()
    with pytest.raises(ValueError, match="seed"):
        fuzz_case(-1)


def test_a_design_one_lsb_off_fails(monkeypatch):
    """The same run with the generated Verilog one LSB high on its last output (the mutant of
    tb.mutation_check) is reported as failing, with mismatches counted."""
    import tb.launch
    from tb.mutation_check import mutate

    real = tb.launch.generate

    def off_by_one(*args, **kw):
        design = real(*args, **kw)
        port = [p["name"] for p in design.meta["ports"]
                if p["direction"] == "out" and p["name"] != "out_valid"][-1]
        return mutate(design, f"{port}_plus_one_lsb")

    monkeypatch.setattr(tb.launch, "generate", off_by_one)
    rec = run_case(_FIRST)
    assert not rec["ok"] and rec["mismatches"] > 0 and rec["failed"], rec
