"""``--design fuzzypi|fuzzypi3`` on general systems (docs/fuzzypi.md, "A general system"): the
generator's options, names and meta, the user flow from an imported ``.fis``, and the
one-line refusals (exit 2)."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from hdl_gen.generate import build

ROOT = Path(__file__).resolve().parent.parent
PI_GENERAL = str(ROOT / "specs" / "pi_general.toml")
PAPER_V2 = str(ROOT / "specs" / "paper_v2.toml")

#: Two inputs, one output, symmetric ranges: a controller a user tuned in MATLAB.
FIS = """[System]
Name='pi_fis'
Type='sugeno'
Version=2.0
NumInputs=2
NumOutputs=1
NumRules=4
AndMethod='min'
OrMethod='max'
ImpMethod='prod'
AggMethod='sum'
DefuzzMethod='wtaver'

[Input1]
Name='de'
Range=[-4 4]
NumMFs=2
MF1='neg':'trapmf',[-4 -4 -1 1]
MF2='pos':'trapmf',[-1 1 4 4]

[Input2]
Name='e'
Range=[-2 2]
NumMFs=2
MF1='neg':'trimf',[-4 -2 2]
MF2='pos':'trimf',[-2 2 4]

[Output1]
Name='du'
Range=[-1 1]
NumMFs=3
MF1='down':'constant',[-0.5]
MF2='lin':'linear',[0.125 0.25 0]
MF3='up':'constant',[0.5]

[Rules]
1 1, 1 (1) : 1
1 2, 2 (1) : 1
2 1, 2 (1) : 1
2 2, 3 (1) : 1
"""


def _run(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "hdl_gen", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=300)


def _one_line_error(proc, *words):
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len([ln for ln in lines if "warning" not in ln]) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    for w in words:
        assert w in proc.stderr, proc.stderr


@pytest.mark.parametrize("spec,match", [
    ("specs/two_outputs.toml", "two inputs (Kp·ΔE feeds input 0, Ki·E input 1) and one output"),
    ("specs/sparse_3in.toml", "this one has 3 inputs"),
    ("specs/prod_tnorm.toml", "needs the [fuzzypi] table"),
])
def test_refused_systems(spec, match, tmp_path):
    _one_line_error(_run("generate", "--design", "fuzzypi", "--spec", spec, "-o",
                         str(tmp_path)), match)


def test_refused_wtsum_binary32(tmp_path):
    text = Path(PI_GENERAL).read_text().replace('defuzz = "wtaver"', 'defuzz = "wtsum"')
    spec = tmp_path / "wtsum.toml"
    spec.write_text(text)
    _one_line_error(_run("generate", "--design", "fuzzypi", "--spec", str(spec), "--divider",
                         "binary32", "-o", str(tmp_path)), "applies to a wtaver system")


def test_imported_fis_flow(tmp_path):
    """A .fis has no [fuzzypi]: refused in one line naming the way; imported to v2 with a
    [fuzzypi] table it generates, and its self-checking testbench passes in Icarus."""
    fis = tmp_path / "pi.fis"
    fis.write_text(FIS)
    _one_line_error(_run("generate", "--design", "fuzzypi", "--fis", str(fis), "--n", "10",
                         "--t", "6", "-o", str(tmp_path)), "[fuzzypi]", "python -m hdl_gen import")
    toml = tmp_path / "pi.toml"
    proc = _run("import", str(fis), "-o", str(toml), "--n", "10", "--t", "6")
    assert proc.returncode == 0, proc.stderr
    toml.write_text(toml.read_text() + "\n[fuzzypi]\nkp = 5.0\nki = 0.25\nymax = 20.0\n"
                                       "vmin = -1.0\nvmax = 1.0\n")
    out = tmp_path / "out"
    proc = _run("generate", "--design", "fuzzypi", "--spec", str(toml), "--arch", "pipeline",
                "-o", str(out))
    assert proc.returncode == 0, proc.stderr
    tbs = sorted(out.glob("*_tb.v"))
    assert len(tbs) == 1
    if shutil.which("iverilog") is None:
        pytest.skip("iverilog is not installed: the generated testbench was not run")
    top = tbs[0].with_name(tbs[0].name[:-len("_tb.v")] + ".v")
    exe = tmp_path / "sim"
    subprocess.run(["iverilog", "-g2012", "-o", str(exe), str(top), str(tbs[0])], check=True,
                   timeout=300)
    res = subprocess.run(["vvp", str(exe)], capture_output=True, text=True, timeout=300)
    assert "PASS" in res.stdout and "FAIL" not in res.stdout, res.stdout


OPTION_CASES = [
    ({"arch": "oneshot"}, "fuzzypi_os_n10_t5_s", 1),
    ({"arch": "pipeline", "divider": "binary32"}, "fuzzypi_p_b32_n10_t5_s", None),
    ({"arch": "pipeline", "rules": "active"}, "fuzzypi_p_n10_t5_s", None),
    ({"arch": "pipeline", "fmax": 100, "target": "ecp5"}, "fuzzypi_p100ecp5_n10_t5_s", None),
    ({"arch": "pipeline", "stages": ("ipm_e", "in", "om", "out")},
     "fuzzypi_p_ipm_e_in_om_out_n10_t5_s", 5),
    ({"arch": "oneshot", "interface": "axis"}, "fuzzypi_os_n10_t5_s", None),
]


@pytest.mark.parametrize("options,prefix,latency", OPTION_CASES,
                         ids=lambda v: "-".join(f"{k}={x}" for k, x in v.items())
                         if isinstance(v, dict) else None)
def test_every_option_builds(options, prefix, latency):
    spec = PAPER_V2 if options.get("rules") == "active" else PI_GENERAL
    if spec == PAPER_V2:
        prefix = prefix.replace("n10_t5", "n8_t4")
    gen = build("fuzzypi", spec=spec, **options)
    assert gen.name.startswith(prefix), gen.name
    meta = gen.meta
    assert meta["system"]["inputs"][0]["port"] == "x0"
    assert meta["parameters"]["divider"] == options.get("divider", "fixed")
    if latency is not None:
        assert meta["latency"] == latency
    if "fmax" in options:
        assert meta["placement"]["fmax_requested_mhz"] == 100
        assert meta["placement"]["estimated_fmax_mhz"] >= 100
        assert "estimated_im_loop_ns" in meta["placement"]
    if options.get("interface") == "axis":
        assert gen.name.endswith("_axis")
    else:
        ports = {p["name"]: p for p in meta["ports"]}
        assert set(ports) == {"clk", "rst", "in_valid", "ysp", "y", "out_valid", "r"}
    json.dumps(meta)


def test_fuzzypi3_joint_limits():
    """One v2 spec for fuzzypi3: the robot scenario's torque limits per joint, as for v1."""
    from golden.setpoints import TORQUE_LIMITS_NM

    gen = build("fuzzypi3", spec=PAPER_V2, n=16, t=10)
    table = gen.meta["channel_limits"]
    limits = list(zip(table["vmin_q"], table["vmax_q"]))
    assert limits == [(round(lo * 2 ** 16), round(hi * 2 ** 16)) for lo, hi in TORQUE_LIMITS_NM]
    assert len(gen.meta["spec_toml"]) == 1 and gen.meta["channels"] == 3


def test_v1_and_v2_paper_tops_compute_alike():
    """The paper's controller as v1 and as v2 at N = 8: same ports and widths."""
    v1 = build("fuzzypi", n=8, t=4, divider="fixed")
    v2 = build("fuzzypi", spec=PAPER_V2, divider="fixed")
    strip = lambda m: [(p["name"], p["width"], p["format"]) for p in m["ports"]]
    assert strip(v1.meta) == strip(v2.meta)
