"""A clone stands alone: no tracked file refers to a path outside the repository, the paper's
tables are package data, and the report tests pass from a copy of the tracked files placed in an
empty temporary directory."""

import fnmatch
import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

__all__ = []

REPO = Path(__file__).resolve().parents[1]

#: Written in pieces so that this file does not match them itself.
_FORBIDDEN = ("../" + "shared", "shared" + "/paper", '"shared", ' + '"paper"',
              '"shared" / ' + '"paper"', "PAPER" + "_DIR=/")
#: Absolute paths into a machine's directories (a user's clone has none of them).
_ABSOLUTE = re.compile(r"(?<![\w.~:/-])/(?:" + "|".join(
    ("wo" + "rk", "ho" + "me", "Us" + "ers", "ro" + "ot", "mnt", "srv", "scratch")) + r")/\w")
#: A relative path climbing out of its directory: ``../x`` (not ``.../``).
_UP = re.compile(r"(?<![.\w])((?:\.\./)+)")
#: ``Path(__file__)...parents[K]``, ``.parent.parent`` and ``os.path.dirname(__file__)`` + "..".
_PARENTS = re.compile(r"__file__\)(?:\.resolve\(\))?\.parents\[(\d+)\]")
_PARENT_CHAIN = re.compile(r"__file__\)(?:\.resolve\(\))?((?:\.parent)+)\b")
_DIRNAME_UP = re.compile(
    r"dirname\((?:os\.path\.(?:abspath|realpath)\()?__file__\)\)?((?:\s*,\s*\"\.\.\")+)")


def tracked_files(root=REPO):
    """The repository's tracked files, relative to ``root`` (``git ls-files``; without git, every
    file under ``root`` except build, cache and hidden directories).

    Parameters
    ----------
    root : Path
        The repository's top directory.
    """
    try:
        out = subprocess.run(["git", "-C", str(root), "ls-files", "-z"], capture_output=True,
                             check=True).stdout.decode()
        files = [Path(p) for p in out.split("\0") if p]
        if files:
            return files
    except (OSError, subprocess.CalledProcessError):
        pass
    skip = {"build", "sim_build", "__pycache__", ".pytest_cache"}
    files = []
    for d, dirs, names in os.walk(root):
        dirs[:] = [x for x in dirs if not x.startswith(".") and x not in skip
                   and not x.endswith(".egg-info")]
        files += [Path(d, n).relative_to(root) for n in names]
    return files


def _text(path):
    data = path.read_bytes()
    if b"\0" in data[:8192]:
        return None
    return data.decode("utf-8", errors="replace")


def outside_references(root=REPO):
    """Every ``file:line: text`` of a tracked file naming a path outside ``root``.

    Parameters
    ----------
    root : Path
        The repository's top directory.
    """
    found = []
    for rel in tracked_files(root):
        text = _text(root / rel)
        if text is None:
            continue
        depth = len(rel.parent.parts)           # directories between the file and the root
        for no, line in enumerate(text.splitlines(), 1):
            bad = [s for s in _FORBIDDEN if s in line]
            bad += [m.group(0) for m in _ABSOLUTE.finditer(line)]
            bad += [m.group(0) for m in _UP.finditer(line) if m.group(1).count("../") > depth]
            if rel.suffix == ".py":
                bad += [m.group(0) for m in _PARENTS.finditer(line) if int(m.group(1)) > depth]
                bad += [m.group(0) for m in _PARENT_CHAIN.finditer(line)
                        if m.group(1).count(".parent") - 1 > depth]
                bad += [m.group(0) for m in _DIRNAME_UP.finditer(line)
                        if m.group(1).count('".."') > depth]
            if bad:
                found.append(f"{rel}:{no}: {bad}")
    return found


def test_no_tracked_file_refers_outside_the_repository():
    assert outside_references() == []


def test_the_check_finds_outside_references(tmp_path):
    def write(path, text):      # "^" keeps the lines of this file from matching the check
        path.write_text(text.replace("^", ""))

    (tmp_path / "pkg").mkdir()
    write(tmp_path / "pkg" / "ok.py",
          'A = Path(__file__).resolve().parents[1] / "reports"\n'
          'B = os.path.join(os.path.dirname(__file__), "..", "synth")\n'
          "C = 'see ../README.md and .../x/'\n")
    write(tmp_path / "pkg" / "bad.py",
          'A = Path(__file__).resolve().parents[^2] / "x"\n'
          'B = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ^"..", "x")\n'
          "C = Path(__file__).parent.parent^.parent\n"
          "D = '../^../x.csv'\n")
    write(tmp_path / "notes.md", "the tables in ../^shared^/paper/ and /wo^rk/main/x.md\n")
    found = outside_references(tmp_path)
    assert sorted(f.split(": ")[0] for f in found) == [
        "notes.md:1", "pkg/bad.py:1", "pkg/bad.py:2", "pkg/bad.py:3", "pkg/bad.py:4"], found


def test_paper_tables_are_tracked_package_data():
    data = REPO / "golden" / "data"
    names = {"paper_results.csv", "paper_mse.csv", "paper_power_table.tex", "README.md"}
    assert names <= {p.name for p in data.iterdir()}
    tracked = {str(p) for p in tracked_files()}
    assert {f"golden/data/{n}" for n in names} <= tracked
    with open(REPO / "pyproject.toml", "rb") as f:
        globs = tomllib.load(f)["tool"]["setuptools"]["package-data"]["golden"]
    for n in names:
        assert any(fnmatch.fnmatch(f"data/{n}", g) for g in globs), (n, globs)
    readme = (data / "README.md").read_text()
    assert "Proposal of a Takagi-Sugeno Fuzzy-PI Controller Hardware" in readme
    for author in ("Silva", "Lopes", "Valderrama", "Fernandes"):
        assert author in readme


def test_report_tests_pass_from_a_copy_of_the_tracked_files(tmp_path):
    # a clone's content placed in an empty directory: no sibling of the repository exists
    clone = tmp_path / "x" / "clone"
    for rel in tracked_files():
        if rel.parts[0] in ("rtl_out", "reports"):
            continue
        (clone / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(REPO / rel, clone / rel)
    env = {k: v for k, v in os.environ.items()
           if k not in ("PAPER_DIR", "PYTEST_XDIST_WORKER", "PYTEST_ADDOPTS")}
    env["PYTHONPATH"] = str(clone)
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           "-p", "no:xdist", "tests/test_synth_report.py"],
                          cwd=clone, env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert " passed" in proc.stdout and "failed" not in proc.stdout
