"""Every tracked text file cites only what the repository holds: the theory is docs/theory.md, never
notes kept outside the repository, and no file refers to a tracker's issue numbers."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

# The patterns are assembled from pieces so that this file does not match itself.
_NOTES = "NOTES" + r"\.md"
_SHARED = "shared" + "/"
CITATIONS = {
    "notes kept outside the repository": re.compile(r"\b" + _NOTES + r"\b|" + _SHARED + "paper", re.IGNORECASE),
    # The word, an optional plural and hash, then digits (examples in test_the_patterns_catch_citations).
    "a tracker issue number": re.compile(r"\b" + "issue" + r"s?\s*#?\d+", re.IGNORECASE),
    # "#12" as a tracker reference: after a start, a space or an opening bracket, and not a CSS colour
    # such as "color: #333;" (followed by ";") or a longer token such as "#1a2b3c".
    "a tracker reference": re.compile(r"(?:^|(?<=[\s(\[]))" + "#" + r"\d{1,6}\b(?![\w;])"),
    "a pull-request number": re.compile(r"\b(?:" + "PR" + r"|pull request)\s*#?\d+\b", re.IGNORECASE),
}


def offences(text: str) -> list[tuple[int, str, str]]:
    """(line number, what, the line) for every citation that points outside the repository."""
    found = []
    for number, line in enumerate(text.splitlines(), start=1):
        for what, pattern in CITATIONS.items():
            if pattern.search(line):
                found.append((number, what, line.strip()))
    return found


def tracked_text_files() -> list[Path]:
    """The repository's tracked files that are text (no NUL byte, valid UTF-8)."""
    git = shutil.which("git")
    if git is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout: the tracked files are unknown")
    listing = subprocess.run([git, "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    files = []
    for name in listing.decode("utf-8").split("\0"):
        path = ROOT / name
        if not name or not path.is_file():
            continue
        data = path.read_bytes()
        if b"\0" in data:
            continue
        try:
            data.decode("utf-8")
        except UnicodeDecodeError:
            continue
        files.append(path)
    return files


def test_no_tracked_file_cites_outside_the_repository():
    files = tracked_text_files()
    assert any(p.name == "theory.md" for p in files), "docs/theory.md is tracked"
    bad = [
        f"{path.relative_to(ROOT)}:{number}: {what}: {line[:100]}"
        for path in files
        for number, what, line in offences(path.read_text(encoding="utf-8"))
    ]
    assert not bad, "cite docs/theory.md#<section> instead:\n" + "\n".join(bad)


@pytest.mark.parametrize(
    "text",
    [
        "see " + "NOTES" + ".md 2.2",
        "Read the notes in ../" + _SHARED + "paper/",
        "Generation (" + "issue" + " 2): the algorithm",
        "the goals of " + "issue" + " 2's speed",
        "The reference generators (" + "issues" + " 2 and 3)",
        "fixed in (" + "#" + "12)",
        "see " + "#" + "7 for the plan",
        "as discussed in " + "PR" + " 31",
    ],
)
def test_the_patterns_catch_citations(text):
    assert offences(text), text


@pytest.mark.parametrize(
    "text",
    [
        "docs/theory.md#rho-and-the-cross-term",
        "td,th{border:1px solid #ccc;padding:.3em} a{color: #333;}",
        "#[derive(Debug)] and #![warn(missing_docs)]",
        "an issue with 2 seeds",
        "eq 13 (Xia et al. 2009), section 2.2 of the theory page",
        "x = 2 # 3 pixels",
    ],
)
def test_the_patterns_spare_ordinary_text(text):
    assert not offences(text), text
