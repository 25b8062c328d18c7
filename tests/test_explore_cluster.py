"""synth.explore on a Dask cluster whose workers hold only the installed package.

The package is built into a wheel from a copy of its sources and installed with ``pip install
--no-deps --target``: the folder a non-editable install puts in ``site-packages``, without the
repository. ``dask scheduler``, two ``dask worker`` processes and ``python -m synth.explore
--scheduler`` then run in an empty temporary folder with only that install on ``PYTHONPATH``,
and every step of both points (generate, the default bit-exact check, MSE, Yosys) must pass on
the workers. The controller is a 2 x 2-rule spec at N = 4, T = 2 and the check runs 1,000
samples, to keep the test cheap.
"""

import importlib.util
import json
import os
import shutil
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest

from synth.explore import results

__all__ = []

REPO = Path(__file__).resolve().parents[1]
#: The packages of pyproject.toml's [tool.setuptools.packages.find].
PACKAGES = ("hdl_gen", "golden", "synth", "tb")
#: What the workers must import from the install, not from a checkout.
MODULES = ("hdl_gen", "golden", "synth.explore.point", "synth.explore.check", "tb.launch",
           "tb.bulk.__main__", "tb.cocotb_tsfimm", "tb.fuzzypi.cocotb_fuzzypi")
SPEC = """\
# two MFs per input, four rules z = A x0 + B x1 + C
n = 4
t = 2

[[input0]]
name = "N"
kind = "rt"
points = [-0.5, 0.5]

[[input0]]
name = "P"
kind = "lt"
points = [-0.5, 0.5]

[[input1]]
name = "N"
kind = "rt"
points = [-0.5, 0.5]

[[input1]]
name = "P"
kind = "lt"
points = [-0.5, 0.5]

[rules]
A = [[0.25, 0.25], [0.25, 0.25]]
B = [[0.25, 0.25], [0.25, 0.25]]
C = [[-0.5, 0.0], [0.0, 0.5]]
"""
SAMPLES = 1000


def _tracked_package_files():
    """Files of the packages that git tracks (``None`` outside a git checkout)."""
    try:
        proc = subprocess.run(["git", "ls-files", "-z", "--", *PACKAGES], cwd=REPO,
                              capture_output=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired):
        return None
    if proc.returncode != 0 or not proc.stdout:
        return None
    return sorted(p for p in proc.stdout.decode().split("\0") if p)


def _pip(argv):
    """``python -m pip ARGV`` (pip's own deprecation warnings are not the project's errors)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONWARNINGS"}
    return subprocess.run([sys.executable, "-m", "pip", *argv], capture_output=True, text=True,
                          env=env, timeout=300)


def _ignore(folder, names):
    return {n for n in names if n in ("__pycache__", "sim_build") or n.endswith(".egg-info")}


def _backend_here() -> bool:
    """True when this environment can build the wheel itself (setuptools >= 70.1, or an older
    one with ``wheel``): no index is needed then."""
    if importlib.util.find_spec("setuptools") is None:
        return False
    from importlib.metadata import version

    major, minor = (int(x) for x in version("setuptools").split(".")[:2])
    return (major, minor) >= (70, 1) or importlib.util.find_spec("wheel") is not None


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    """A wheel of the project, built by pip from a clean copy of its sources."""
    src = tmp_path_factory.mktemp("src")
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy2(REPO / name, src / name)
    for pkg in PACKAGES:
        shutil.copytree(REPO / pkg, src / pkg, ignore=_ignore)
    out = tmp_path_factory.mktemp("wheel")
    argv = ["wheel", "--no-deps", "-q", "--wheel-dir", str(out), str(src)]
    if _backend_here():
        argv[1:1] = ["--no-build-isolation", "--no-index"]
    proc = _pip(argv)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    (path,) = out.glob("tsfuzzy_hdl-*.whl")
    return path


def test_wheel_holds_every_file_of_the_packages(wheel):
    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
    for need in ("tb/__init__.py", "tb/launch.py", "tb/bulk/__main__.py",
                 "tb/bulk/verilated.py", "tb/cocotb_tsfimm.py", "tb/fuzzypi/cocotb_fuzzypi.py",
                 "tb/data/smooth_2in.toml", "synth/explore/check.py"):
        assert need in names, f"{need} is not installed"
    tracked = _tracked_package_files()
    if tracked is None:
        pytest.skip("not a git checkout: the wheel is compared with git's file list only")
    missing = [p for p in tracked if p not in names and not p.endswith(".gitignore")]
    assert not missing, f"files of the packages missing from the wheel: {missing}"


def test_build_root_of_a_checkout_an_installation_and_tb_sim_build(tmp_path, monkeypatch):
    from tb import launch

    monkeypatch.delenv("TB_SIM_BUILD", raising=False)
    assert launch.sim_build_root() == REPO / "tb" / "sim_build"
    installed = tmp_path / "site-packages"       # tb/ without a pyproject.toml beside it
    (installed / "tb").mkdir(parents=True)
    monkeypatch.setattr(launch, "REPO_ROOT", installed)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    assert launch.sim_build_root() == tmp_path / "cache" / "tsfuzzy-hdl" / "sim_build"
    monkeypatch.setenv("TB_SIM_BUILD", str(tmp_path / "mine"))
    assert launch.sim_build_root() == tmp_path / "mine"


def test_check_finds_tb_through_the_package_not_the_working_folder(tmp_path, monkeypatch):
    import tb
    from synth.explore import check

    monkeypatch.chdir(tmp_path)
    assert check.tb_root() == Path(tb.__file__).resolve().parents[1]
    env = check._tb_path_env()
    if env:              # a checkout: its folder first, so a child imports the same tb
        assert env["PYTHONPATH"].split(os.pathsep)[0] == str(check.tb_root())


def _clean_env(site):
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "PYTHONSAFEPATH") and not k.startswith("TB_")}
    env["PYTHONPATH"] = str(site)
    # one point per single-threaded worker, as the local cluster of synth.explore.engine
    env["DASK_DISTRIBUTED__SCHEDULER__WORKER_SATURATION"] = "1.0"
    return env


def _stop(procs):
    for p in reversed(procs):
        if p.poll() is None:
            p.terminate()
    for p in procs:
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait(timeout=20)


@pytest.mark.synth
def test_sweep_on_workers_with_only_the_installed_package(wheel, tmp_path):
    t0 = time.monotonic()
    site = tmp_path / "site-packages"
    proc = _pip(["install", "--no-deps", "--no-index", "-q", "--target", str(site), str(wheel)])
    assert proc.returncode == 0, proc.stdout + proc.stderr
    run_dir = tmp_path / "anywhere"      # the working folder of every process: empty
    run_dir.mkdir()
    spec = tmp_path / "tiny.toml"
    spec.write_text(SPEC)
    env = _clean_env(site)
    sfile = tmp_path / "scheduler.json"
    logs = {}

    def start(name, argv):
        logs[name] = open(tmp_path / f"{name}.log", "w")
        return subprocess.Popen(argv, cwd=run_dir, env=env, stdout=logs[name],
                                stderr=subprocess.STDOUT)

    def tail():
        return "\n".join(f"--- {n}\n" + (tmp_path / f"{n}.log").read_text()[-3000:]
                         for n in logs)

    procs = [start("scheduler", [sys.executable, "-m", "distributed.cli.dask_scheduler",
                                 "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                 "--scheduler-file", str(sfile)])]
    try:
        deadline = time.monotonic() + 120
        while not (sfile.exists() and sfile.stat().st_size):
            assert procs[0].poll() is None and time.monotonic() < deadline, tail()
            time.sleep(0.1)
        address = json.loads(sfile.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        for i in range(2):
            procs.append(start(f"worker{i}", [
                sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1",
                "--nworkers", "1", "--host", "127.0.0.1", "--no-dashboard"]))
        from distributed import Client

        with Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=120)
            probe = ("{m: __import__('importlib.util').util.find_spec(m).origin for m in "
                     f"{MODULES!r}}}")
            where = client.run(eval, probe)
            cwd = client.run(os.getcwd)
        assert len(where) == 2 and set(cwd.values()) == {str(run_dir)}
        for files in where.values():
            for module, origin in files.items():
                assert Path(origin).resolve().is_relative_to(site.resolve()), (module, origin)
        out = tmp_path / "out"
        sweep = subprocess.run(
            [sys.executable, "-m", "synth.explore", "--design", "tsfimm", "--spec", str(spec),
             "--arch", "oneshot,pipeline", "--n", "4", "--t", "2", "--target", "xc6v",
             "--check-samples", str(SAMPLES), "--out", str(out), "--scheduler", address],
            cwd=run_dir, env=env, capture_output=True, text=True, timeout=900)
        rows = results.read_rows(out / "results.csv") if (out / "results.csv").exists() else []
        assert sweep.returncode == 0, sweep.stdout[-3000:] + sweep.stderr[-3000:] + tail()
    finally:
        _stop(procs)
        for fh in logs.values():
            fh.close()
    assert sorted(r["arch"] for r in rows) == ["oneshot", "pipeline"]
    for r in rows:
        assert r["error"] is None, r["error"]
        assert r["check"] == "bulk"
        assert (r["check_samples"], r["check_mismatches"]) == (SAMPLES, 0)
        assert r["NLUT"] > 0 and r["v6_estimate_mhz"] > 0
    assert len({r["worker"] for r in rows}) == 2, "each worker should have run a point"
    assert not list(site.rglob("sim_build")), "a build was written into the installation"
    assert list((out / "work").rglob("lib*.so")), "the check built nothing in the work folder"
    print(f"cluster sweep: 2 points in {time.monotonic() - t0:.1f} s")
