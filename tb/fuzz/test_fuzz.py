"""CI share of the differential fuzzing: a few random specs on Verilator.

``FUZZ_SPECS`` (default 3) specs from seed ``FUZZ_SEED`` (default 1000); ``make fuzz`` runs
many more (:mod:`tb.fuzz.__main__`).
"""

import os

import pytest

from tb.fuzz.campaign import DEFAULT_SEED, MIN_RANDOM, run_case

__all__ = ["test_random_spec_matches_golden", "test_random_active_spec_matches_golden",
           "test_overlapping_specs_are_refused"]

_FIRST = int(os.environ.get("FUZZ_SEED", str(DEFAULT_SEED)))
_SEEDS = range(_FIRST, _FIRST + int(os.environ.get("FUZZ_SPECS", "3")))
_ACTIVE_SEEDS = range(_FIRST, _FIRST + int(os.environ.get("FUZZ_ACTIVE_SPECS", "2")))


@pytest.mark.parametrize("seed", _SEEDS)
def test_random_spec_matches_golden(seed):
    rec = run_case(seed)
    assert rec["ok"], f"fuzz seed {seed} (N={rec['n']} T={rec['t']} arch={rec['arch']}): " \
                      f"{rec['error'] or 'no sample compared'}"
    assert rec["checked_valid"] >= MIN_RANDOM
    assert rec["mismatches"] == 0


@pytest.mark.parametrize("seed", _ACTIVE_SEEDS)
def test_random_active_spec_matches_golden(seed):
    rec = run_case(seed, rules="active")
    assert rec["ok"], f"fuzz seed {seed} --rules active (N={rec['n']} T={rec['t']} " \
                      f"arch={rec['arch']}): {rec['error'] or 'no sample compared'}"
    assert rec["checked_valid"] >= MIN_RANDOM
    assert rec["mismatches"] == 0


def test_overlapping_specs_are_refused():
    """The random specs of the dense fuzzing mostly overlap three MFs: --rules active refuses
    exactly those that violate the precondition, with a one-line error, and builds the rest."""
    import warnings

    from golden.active import ActiveRuleError, holds
    from golden.general.convert import controller_plan
    from golden.spec import SpecWarning, random_spec
    from hdl_gen.generate import build

    refused = 0
    for seed in range(_FIRST, _FIRST + 12):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SpecWarning)
            spec = random_spec(seed, n=6, t=4)
        if holds(controller_plan(spec)):
            assert build("tsfimm", spec=spec, rules="active").name.endswith("_active")
            continue
        with pytest.raises(ActiveRuleError) as exc:
            build("tsfimm", spec=spec, rules="active")
        assert "\n" not in str(exc.value) and "--rules all" in str(exc.value)
        refused += 1
    assert refused >= 6
