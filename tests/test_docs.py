"""Self-contained documents: what a user reads cites only what the repository holds.

The README and ``docs/`` name no document that is not in the repository (the contract is
``docs/spec.md``), every relative link and every repository path they mention exists, the
README's table of contents points at its headings, and its Layout section names every module of
``hdl_gen/``, ``golden/``, ``tb/`` and ``synth/``.
"""

import re
from pathlib import Path

import pytest

from test_self_contained import REPO, tracked_files

__all__ = []

#: The documents a user reads first.
DOCS = ("README.md", "tb/README.md", "synth/README.md", "golden/data/README.md")
#: Top-level directories of the repository whose paths the documents may mention.
TOP = ("docs", "golden", "hdl_gen", "synth", "tb", "tests", "specs", "reports", "rtl_out")
#: Packages whose every module the README's Layout section names.
PACKAGES = ("hdl_gen", "golden", "tb", "synth")

#: A citation of a document the repository does not hold (written in pieces: not itself one).
_FOREIGN = re.compile("SPEC" + r"(?: §|\.md\b)")
_LINK = re.compile(r"\]\(([^)\s]+)\)")
_PATH = re.compile(r"(?<![\w./<-])((?:" + "|".join(TOP) + r")/[\w./-]*)")
_HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*$", re.M)


def _documents():
    docs = [Path(d) for d in DOCS]
    docs += sorted(p.relative_to(REPO) for p in (REPO / "docs").glob("*.md"))
    return docs


def _slug(heading):
    """GitHub's anchor of a Markdown heading."""
    text = re.sub(r"[`*_]|\[([^\]]*)\]\([^)]*\)", r"\1", heading).strip().lower()
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def _without_code_blocks(text):
    return re.sub(r"^```.*?^```", "", text, flags=re.M | re.S)


def broken_references(doc, root=REPO):
    """Links and repository paths of one Markdown file that do not exist.

    Parameters
    ----------
    doc : Path
        The document, relative to ``root``.
    root : Path
        The repository's top directory.
    """
    text = (root / doc).read_text()
    bad = []
    anchors = {_slug(h) for _, h in _HEADING.findall(_without_code_blocks(text))}
    for target in _LINK.findall(text):
        if re.match(r"[a-z]+:", target):
            continue
        path, _, anchor = target.partition("#")
        if not path:
            if anchor not in anchors:
                bad.append(f"{doc}: #{anchor} is no heading")
            continue
        if not (root / doc.parent / path).exists():
            bad.append(f"{doc}: link {target}")
    for m in _PATH.finditer(text):
        path = m.group(1).rstrip(".,:;")
        if "..." in path or text[m.end():m.end() + 1] in "<*{":
            continue                        # a pattern such as tb/sim_build/axis_<design>/
        if {"sim_build", "build"} & set(Path(path).parts):
            continue                        # a directory the tools write
        if not (root / path).exists():
            bad.append(f"{doc}: {path}")
    return bad


def test_no_document_outside_the_repository_is_cited():
    found = []
    for rel in tracked_files():
        try:
            text = (REPO / rel).read_text()
        except (UnicodeDecodeError, IsADirectoryError):
            continue
        found += [f"{rel}:{no}" for no, line in enumerate(text.splitlines(), 1)
                  if _FOREIGN.search(line)]
    assert found == []


@pytest.mark.parametrize("doc", _documents(), ids=str)
def test_every_link_and_path_exists(doc):
    assert broken_references(doc) == []


def test_the_check_finds_broken_references(tmp_path):
    d = "docs"                  # kept out of the literal paths: this file is checked as well
    (tmp_path / d).mkdir()
    (tmp_path / d / "a.md").write_text("# A\n")
    (tmp_path / "README.md").write_text(
        f"# Top\n\n## Quick start\n\n[ok]({d}/a.md) [ok](#quick-start) `{d}/a.md` "
        f"`tb/sim_build/x_<design>/` [gone]({d}/gone.md) [no](#nowhere) `{d}/b.md` "
        f"see {d}/c.md.\n")
    assert broken_references(Path("README.md"), tmp_path) == [
        f"README.md: link {d}/gone.md", "README.md: #nowhere is no heading",
        f"README.md: {d}/gone.md", f"README.md: {d}/b.md", f"README.md: {d}/c.md"]


def _layout():
    text = (REPO / "README.md").read_text()
    start = text.index("\n## Layout\n")
    end = text.find("\n## ", start + 1)
    return text[start:end if end > 0 else None]


def _modules(package):
    skip = {"sim_build", "build", "__pycache__"}
    return sorted(str(p.relative_to(REPO)) for p in (REPO / package).rglob("*.py")
                  if not skip & set(p.relative_to(REPO).parts))


@pytest.mark.parametrize("package", PACKAGES)
def test_layout_names_every_module(package):
    names = set(re.findall(r"`([\w/]+\.py)`", _layout()))
    modules = _modules(package)
    assert len(modules) > 3
    assert [m for m in modules if m not in names] == []


def test_layout_names_every_module_of_hdl_gen():
    # the generator's modules, each on a line of its own with a description
    layout = _layout()
    for m in _modules("hdl_gen"):
        line = next(ln for ln in layout.splitlines() if f"`{m}`" in ln)
        assert re.search(rf"`{re.escape(m)}` \| \S.{{10,}} \|$", line), line


def test_every_cited_docs_page_exists():
    # code, help texts, reports: each docs/<page>.md they cite is in the repository
    cited = re.compile(r"(?<![\w./-])docs/([\w.-]+\.md)")
    found = []
    for rel in tracked_files():
        try:
            text = (REPO / rel).read_text()
        except (UnicodeDecodeError, IsADirectoryError):
            continue
        found += [f"{rel}: docs/{page}" for page in cited.findall(text)
                  if not (REPO / "docs" / page).is_file()]
    assert found == []
