"""A fresh machine installs with the README's command, and CI does what a fresh machine does.

``pip install --dry-run -e '.[dev]'`` in a throwaway virtualenv resolves every requirement
from the package index alone (nothing of this environment is reused), so a requirement that
the index cannot satisfy (a ``>=`` specifier on a package that exists only as pre-releases)
fails here. ``.ci/run`` is run with a stand-in ``make`` that reports the Python it was given:
it must be a new virtualenv's, never the one the run was started from.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_requirements_resolve_in_a_fresh_virtualenv(tmp_path):
    # a venv with pip (the index is reached through pip's own configuration)
    subprocess.run([sys.executable, "-m", "venv", str(tmp_path / "venv")], check=True)
    pip = tmp_path / "venv" / "bin" / "pip"
    # pip's own vendored code still warns (pkg_resources): not under the tests' warnings filter
    env = {k: v for k, v in os.environ.items()
           if k not in ("PIP_NO_INDEX", "VIRTUAL_ENV", "PYTHONWARNINGS")}
    res = subprocess.run([str(pip), "install", "--dry-run", "-q", "-e", ".[dev]"], cwd=ROOT,
                         env=env, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-3000:]


def test_ci_runs_the_readme_commands_in_a_new_virtualenv(tmp_path):
    bindir = tmp_path / "bin"
    bindir.mkdir()
    log = tmp_path / "make.log"
    # a stand-in make: records its target and the Python on PATH, then succeeds
    (bindir / "make").write_text(textwrap.dedent(f"""\
        #!/bin/sh
        echo "$1 $(command -v python3) ${{VIRTUAL_ENV:-none}}" >> {log}
        """))
    (bindir / "make").chmod(0o755)
    env = dict(os.environ, PATH=f"{bindir}:{os.environ['PATH']}")
    env.pop("VIRTUAL_ENV", None)
    res = subprocess.run(["bash", str(ROOT / ".ci" / "run")], env=env, capture_output=True,
                         text=True, timeout=300)
    assert res.returncode == 0, res.stderr
    lines = [line.split() for line in log.read_text().splitlines()]
    assert [line[0] for line in lines] == ["install", "test"]
    started_from = Path(sys.prefix).resolve()
    for _, python, venv in lines:
        assert venv != "none"
        assert Path(python).resolve().parent.parent != started_from
        assert Path(python).parent == Path(venv) / "bin"
        # the temporary virtualenv is gone after the run
        assert not Path(venv).exists()
    # the README's first commands are the ones CI runs
    readme = (ROOT / "README.md").read_text()
    assert "make install" in readme and "make test" in readme
