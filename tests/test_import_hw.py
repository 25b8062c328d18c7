# amaranth: UnusedElaboratable=no
"""Imported systems through the hardware: each of our .fis/.fll test files, as the importer
hands it to the generator (breakpoints on the grid), elaborated by hdl_gen.general and simulated
(amaranth.sim) against the golden model every cycle (the bench of tests/test_hdl_general.py)."""

import warnings
from pathlib import Path

import pytest

from golden.general.importers import load_imported
from golden.general.plan import make_general_plan
from golden.spec import SpecWarning
from hdl_gen.general import GeneralTSFIM

from test_hdl_general import _check

DATA = Path(__file__).parent / "data"
FILES = [("imp_pw2.fis", "fis"), ("imp_smooth3.fis", "fis"), ("imp_offgrid.fis", "fis"),
         ("imp_terms.fll", "fll"), ("imp_ramp.fis", "fis")]   # the last: fuzzylite's rampmf


@pytest.mark.parametrize("name,kind", FILES, ids=[f[0] for f in FILES])
def test_imported_system_bit_exact_in_hardware(name, kind):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        system = load_imported(DATA / name, kind, n=8, t=4, snap=True)
        plan = make_general_plan(system)
    _check(plan, GeneralTSFIM(plan=plan, arch="pipeline"), count=80, seed=4)
