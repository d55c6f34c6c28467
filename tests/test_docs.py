"""The documentation stays inside the repository: no file cites the paper notes a clone does not have, and
every citation of a ``docs/`` page names a page and a heading that exist."""

import os
import re
import subprocess
import sys
import unicodedata
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
OUTSIDE_NOTES = "NOTES" + ".md"  # spelled apart so that this file does not cite it either
CITATION = re.compile(r"docs/([\w./-]+\.md)(?:#([\w-]+))?")


def _tracked_text_files() -> list[Path]:
    try:
        listed = subprocess.run(
            ["git", "ls-files", "-z"], cwd=ROOT, check=True, capture_output=True, text=True
        ).stdout.split("\0")
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    files = []
    for name in filter(None, listed):
        path = ROOT / name
        if path.is_file():
            try:
                path.read_text(encoding="utf-8")
            except UnicodeDecodeError:
                continue
            files.append(path)
    return files


def _slug(heading: str) -> str:
    """The anchor MkDocs (Python-Markdown's toc) gives a heading."""
    text = unicodedata.normalize("NFKD", heading).encode("ascii", "ignore").decode()
    text = re.sub(r"[^\w\s-]", "", text).strip().lower()
    return re.sub(r"[-\s]+", "-", text)


def _anchors(page: Path) -> set[str]:
    text = re.sub(r"```.*?```", "", page.read_text(encoding="utf-8"), flags=re.S)
    return {_slug(m.group(1)) for m in re.finditer(r"^#{1,6}\s+(.+?)\s*#*\s*$", text, flags=re.M)}


def test_no_tracked_file_cites_the_outside_notes():
    citing = [str(p.relative_to(ROOT)) for p in _tracked_text_files() if OUTSIDE_NOTES in p.read_text("utf-8")]
    assert citing == []


def test_every_docs_citation_of_a_section_names_a_page_and_a_heading_that_exist():
    """A section of a docs page cited from code, missions or pages; ``mkdocs build --strict`` checks links."""
    broken = []
    for path in _tracked_text_files():
        for number, line in enumerate(path.read_text("utf-8").splitlines(), 1):
            for match in CITATION.finditer(line):
                page, anchor = ROOT / "docs" / match.group(1), match.group(2)
                if anchor and not page.is_file():
                    broken.append(f"{path.relative_to(ROOT)}:{number}: no page {match.group(0)}")
                elif anchor and anchor not in _anchors(page):
                    broken.append(f"{path.relative_to(ROOT)}:{number}: no heading {match.group(0)}")
    assert broken == []


def test_slug_follows_the_table_of_contents_rule():
    assert _slug("CM-SA") == "cm-sa"
    assert _slug("The paper's headline figures") == "the-papers-headline-figures"
    assert _slug("Which method inspects what") == "which-method-inspects-what"


@pytest.mark.slow
def test_every_quoted_figure_is_what_the_commands_print_now():
    """``docs/figures.py --check`` reruns every quoted command; a stale block names itself."""
    done = subprocess.run(
        [sys.executable, str(ROOT / "docs" / "figures.py"), "--check"], cwd=ROOT, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stdout + done.stderr


def test_the_documentation_site_builds_with_warnings_as_errors(tmp_path):
    """What CI runs: a page left out of the nav, a broken link or a missing anchor fails the build."""
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={**os.environ, "NO_MKDOCS_2_WARNING": "1"},
    )
    assert done.returncode == 0, done.stdout + done.stderr


def test_every_relative_link_of_the_readme_names_a_file_of_the_repository():
    """The README is outside the site, so ``mkdocs build --strict`` does not check its links."""
    readme = (ROOT / "README.md").read_text("utf-8")
    targets = [m.group(1) for m in re.finditer(r"\]\(([^)#:]+)(?:#[^)]*)?\)", readme)]
    assert targets and [t for t in targets if not (ROOT / t).exists()] == []
