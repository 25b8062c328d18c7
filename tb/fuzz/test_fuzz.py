"""CI share of the differential fuzzing: a few random specs on Verilator.

``FUZZ_SPECS`` (default 3) specs from seed ``FUZZ_SEED`` (default 1000); ``make fuzz`` runs
many more (:mod:`tb.fuzz.__main__`).
"""

import os

import pytest

from tb.fuzz.campaign import DEFAULT_SEED, MIN_RANDOM, run_case

__all__ = ["test_random_spec_matches_golden"]

_FIRST = int(os.environ.get("FUZZ_SEED", str(DEFAULT_SEED)))
_SEEDS = range(_FIRST, _FIRST + int(os.environ.get("FUZZ_SPECS", "3")))


@pytest.mark.parametrize("seed", _SEEDS)
def test_random_spec_matches_golden(seed):
    rec = run_case(seed)
    assert rec["ok"], f"fuzz seed {seed} (N={rec['n']} T={rec['t']} arch={rec['arch']}): " \
                      f"{rec['error'] or 'no sample compared'}"
    assert rec["checked_valid"] >= MIN_RANDOM
    assert rec["mismatches"] == 0
