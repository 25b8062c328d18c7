"""Command-line paths the README advertises: ``make sim INTERFACE=axis``, ``make bulk`` and
``make formal`` with only the variables that are set, ``tb.bulk --verilog`` with the latency
of its JSON sidecar, and one-line errors (exit 2) for bad values of ``tb.simulate``,
``tb.bulk``, ``tb.formal``, ``golden eval`` and ``hdl_gen generate``.
"""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent

__all__ = []


@pytest.fixture
def env():
    """The environment without any design variable of the caller (make would pass them on)."""
    from hdl_gen.options import OPTIONS, make_variable

    drop = {make_variable(o) for o in OPTIONS} | {"SIM", "SIMFLAGS", "OUT", "TARGET", "WAVES",
                                                  "SAMPLES", "MAKEFLAGS"}
    clean = {k: v for k, v in os.environ.items() if k not in drop}
    return dict(clean, PYTHONPATH=str(ROOT))


def _make(target, env, *args):
    return subprocess.run(["make", "-s", "--no-print-directory", "-C", str(ROOT), target,
                           f"PYTHON={sys.executable}", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=900)


def _py(env, *args, cwd=ROOT):
    return subprocess.run([sys.executable, *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=900)


def _one_line_error(proc, *words):
    """Exit 2 and exactly one line on stderr (after the option echo of hdl_gen.options) that
    names every word."""
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    lines = [ln for ln in lines if not ln.startswith(sys.executable)]
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    for word in words:
        assert word in lines[0], lines[0]
    return lines[0]


# --- make sim on an AXI4-Stream top ----------------------------------------------------------

def test_make_sim_runs_the_axis_bench_on_an_axis_top(env):
    proc = _make("sim", env, "SIM=icarus", "ARCH=pipeline", "INTERFACE=axis",
                 "SIMFLAGS=--random 100 --short 100")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = proc.stdout.splitlines()
    assert len(lines) == 1, proc.stdout
    assert lines[0].startswith("tsfimm_p_n8_t4_axis (icarus): 6 cocotb tests passed, "), lines
    assert " 0 mismatches " in lines[0]
    checked = int(lines[0].split("passed, ")[1].split(" valid")[0].replace(",", ""))
    assert checked >= 5 * 100, lines[0]            # every stream reported its results


def test_axis_bench_golden_model_follows_the_divider():
    """The AXI4-Stream bench compares with the golden model of the generated divider (they
    differ at N = 16 on some inputs)."""
    from golden.plan import make_plan
    from golden.spec import paper_controller
    from golden.tsfim import evaluate
    from tb.axis.cocotb_axis import golden_outputs

    plan = make_plan(paper_controller(n=16, t=10))
    rng = np.random.default_rng(1)
    x0, x1 = rng.integers(-2 ** 16, 2 ** 16, size=(2, 200_000))
    fixed = evaluate(plan.tsfim, x0, x1, divider="fixed")
    differ = fixed != evaluate(plan.tsfim, x0, x1)
    assert differ.sum() > 10
    cols = {"x0": x0[differ], "x1": x1[differ]}
    assert np.array_equal(golden_outputs("tsfimm", plan, cols, "fixed")["vd"], fixed[differ])


# --- tb.simulate: sample counts and seed -----------------------------------------------------

@pytest.mark.parametrize("flags,words", [
    (("--short", "10"), ("--short", ">= 100", "10")),
    (("--random", "0"), ("--random", ">= 100")),
    (("--seed", "-1"), ("--seed", ">= 0", "-1")),
])
def test_simulate_bad_counts_are_one_line(env, flags, words):
    proc = _py(env, "-m", "tb.simulate", "--design", "tsfimm", "--n", "8", "--t", "4",
               "--sim", "icarus", *flags)
    _one_line_error(proc, *words)


def test_gappy_valid_has_valid_and_idle_cycles_at_any_length():
    from tb.stimuli import gappy_valid

    for count in (2, 3, 10, 40, 100):
        for seed in range(60):
            valid = gappy_valid(np.random.default_rng(seed), count)
            assert valid[0] == 1 and 0 < valid.sum() < count, (count, seed)
    with pytest.raises(ValueError, match="at least 2"):
        gappy_valid(np.random.default_rng(0), 1)
