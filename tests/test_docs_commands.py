"""Every command and Python snippet of README.md and docs/*.md runs as written.

The rule (CONTRIBUTING.md, "Docs that run"):

- every fenced block has a language tag; ``sh`` blocks are commands, ``python`` blocks are code, and
  ``text`` (synopses, outputs, tables) and the others are never run, nor ``python notest`` / ``sh notest``
  (a study that takes minutes; the page says so beside it);
- each line of an ``sh`` block runs through the shell, except blank lines, ``#`` comments and lines
  starting with ``make`` (they build the project this test runs in); a line ending in ``\\`` continues
  on the next;
- the ``python`` blocks of a page run in one namespace, in page order, interleaved with its commands;
- each page starts in an empty scratch folder: its inputs are made by its own earlier commands
  (``anisoterrain generate ...``, ``anisoterrain sample jacksboro -o jacksboro.tif``), never files
  that nothing ships;
- a command must exit 0 within :data:`TIMEOUT` seconds, and the pages together are kept to a few minutes.

A page's failures are reported together (the line, the command, the end of its stderr), not only the first.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import resource
import signal
import subprocess
import sys
import time
import traceback
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^```([^\n`]*)\n(.*?)^```[ \t]*$", re.MULTILINE | re.DOTALL)
TIMEOUT = 300  # seconds (wall clock, on a loaded machine) for one command or one snippet
PAGE_TIMEOUT = 1800  # seconds for a page: the README's ~90 s of CPU took 8 minutes on a machine shared eightfold
_RUNS: dict[Path, tuple[Path, list, list]] = {}


def fenced_blocks(text):
    """``(language, first line number of the body, body)`` of every fenced block of a Markdown ``text``."""
    return [(m.group(1).strip(), text.count("\n", 0, m.start()) + 2, m.group(2)) for m in FENCE.finditer(text)]


def shell_commands(body, first_line=1):
    """``(line number, command)`` of the lines of an ``sh`` block that the rule runs."""
    commands, pending, start = [], "", None
    for number, line in enumerate(body.splitlines(), start=first_line):
        if start is None:
            start = number
        if line.rstrip().endswith("\\"):
            pending += line.rstrip()[:-1] + " "
            continue
        command, pending = (pending + line).strip(), ""
        if command and not command.startswith("#") and not re.match(r"make(\s|$)", command):
            commands.append((start, command))
        start = None
    return commands


def page_steps(page):
    """The steps of ``page`` in page order: ``("sh", line, command)`` and ``("python", line, code)``."""
    steps = []
    for language, line, body in fenced_blocks(page.read_text()):
        if language == "sh":
            steps += [("sh", number, command) for number, command in shell_commands(body, line)]
        elif language == "python":
            steps.append(("python", line, body))
    return steps


@contextlib.contextmanager
def _inside(folder):
    before = os.getcwd()
    os.chdir(folder)
    try:
        yield
    finally:
        os.chdir(before)


def _run_step(kind, line, text, folder, namespace, env):
    """None when the step succeeds, else a few lines saying how it failed."""
    if kind == "sh":
        # its own process group, so that a timeout ends the command and not only its shell
        with subprocess.Popen(
            text, shell=True, cwd=folder, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            start_new_session=True,
        ) as process:  # fmt: skip
            try:
                stdout, stderr = process.communicate(timeout=TIMEOUT)
            except subprocess.TimeoutExpired:
                os.killpg(process.pid, signal.SIGKILL)
                process.communicate()
                return f"timed out after {TIMEOUT} s"
        if process.returncode != 0:
            return f"exit {process.returncode}: {(stderr or stdout).strip()[-1500:]}"
        return None
    with _inside(folder), contextlib.redirect_stdout(io.StringIO()):
        try:
            exec(compile(text, f"snippet at line {line}", "exec"), namespace)
        except Exception:  # report it with the others, keep running the page
            return traceback.format_exc(limit=-3)[-1500:]
    return None


def _cpu_seconds():
    """CPU time used so far by this process and its finished children (the machine may be shared: wall
    time says little)."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def run_page(page, folder):
    """Run every step of ``page`` in ``folder``; returns ``(failures, timings)``, timings as
    ``(CPU seconds, wall seconds, "page:line", first line)``."""
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONHASHSEED="0")
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    namespace = {"__name__": "__docs__"}
    failures, timings = [], []
    for kind, line, text in page_steps(page):
        start, cpu = time.perf_counter(), _cpu_seconds()
        problem = _run_step(kind, line, text, folder, namespace, env)
        where = f"{page.name}:{line}"
        timings.append((_cpu_seconds() - cpu, time.perf_counter() - start, where, text.splitlines()[0]))
        if problem:
            shown = text.strip() if kind == "sh" else f"the python block starting {text.splitlines()[0]!r}"
            failures.append(f"{where}: {shown}\n    {problem}")
    return failures, timings


def page_run(page, tmp_path_factory):
    """The run of ``page``, once per session (the README's outputs are checked by a second test)."""
    if page not in _RUNS:
        folder = tmp_path_factory.mktemp(page.stem)
        _RUNS[page] = (folder, *run_page(page, folder))
    return _RUNS[page]


@pytest.mark.parametrize("page", PAGES, ids=[p.name for p in PAGES])
def test_every_fenced_block_is_tagged(page):
    untagged = [line for language, line, _ in fenced_blocks(page.read_text()) if not language]
    assert not untagged, f"{page.name}: fenced blocks without a language (sh, python, text, ...) at lines {untagged}"


def test_the_rule_reads_blocks_as_documented():
    text = "a\n```sh\nmake test\n# note\nanisoterrain generate fbs \\\n  --hurst 0.5 -o d.tif  # why\n\n```\n"
    text += "```text\nanisoterrain sar DEM -o OUT [--looks L]\n```\n```python\nx = 1\n```\n"
    blocks = fenced_blocks(text)
    assert [(language, line) for language, line, _ in blocks] == [("sh", 3), ("text", 10), ("python", 13)]
    assert shell_commands(blocks[0][2], 3) == [(5, "anisoterrain generate fbs    --hurst 0.5 -o d.tif  # why")]


def test_a_command_that_hangs_is_ended(tmp_path, monkeypatch):
    import test_docs_commands

    monkeypatch.setattr(test_docs_commands, "TIMEOUT", 1)
    page = tmp_path / "page.md"
    page.write_text("```sh\npython -c 'import time; time.sleep(60)'\n```\n")
    start = time.perf_counter()
    failures, _ = run_page(page, tmp_path)
    assert len(failures) == 1 and "timed out after 1 s" in failures[0]
    assert time.perf_counter() - start < 30


def test_a_failing_command_is_reported_with_the_others(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("```sh\nanisoterrain analyze missing.tif\npython -c 'print(1)'\nfalse\n```\n```python\n1/0\n```\n")
    failures, timings = run_page(page, tmp_path)
    assert [f.split(":")[1] for f in failures] == ["2", "4", "7"]
    assert "missing.tif" in failures[0] and "ZeroDivisionError" in failures[2]
    assert len(timings) == 4


@pytest.mark.slow
@pytest.mark.timeout(PAGE_TIMEOUT)
@pytest.mark.parametrize("page", PAGES, ids=[p.name for p in PAGES])
def test_page_runs(page, tmp_path_factory):
    _, failures, timings = page_run(page, tmp_path_factory)
    cpu, wall = sum(t[0] for t in timings), sum(t[1] for t in timings)
    print(f"\n{page.name}: {len(timings)} steps, {cpu:.1f} s CPU, {wall:.1f} s wall; the slowest (CPU, wall):")
    for seconds, elapsed, where, first in sorted(timings, reverse=True)[:3]:
        print(f"  {seconds:6.1f} s {elapsed:6.1f} s  {where}  {first[:80]}")
    assert not failures, f"{len(failures)} of {len(timings)} steps of {page.name} failed:\n" + "\n".join(failures)


def _readme_output(flag_value, tmp_path_factory):
    """The path of the README's output ``flag_value`` and the command that wrote it."""
    readme = PAGES[0]
    folder, _, _ = page_run(readme, tmp_path_factory)
    writers = [text for kind, _, text in page_steps(readme) if kind == "sh" and f"-o {flag_value}" in text]
    assert writers, f"the README writes {flag_value}"
    return folder / flag_value, writers[0]


@pytest.mark.slow
@pytest.mark.timeout(PAGE_TIMEOUT)
def test_readme_main_example_has_realistic_slopes(tmp_path_factory):
    """The main example's terrain (the README's ``-o dem3.tif`` command, reused by the other commands) has a
    median slope of 10-30 degrees, the range of real hills and mountains (steeper is mostly layover to a SAR).

    The slope is measured here independently of the package: central differences over the pixel size
    (``numpy.gradient``), slope = arctan |grad z|."""
    import numpy as np
    import rasterio

    path, command = _readme_output("dem3.tif", tmp_path_factory)
    assert command.startswith("anisoterrain generate"), command
    with rasterio.open(path) as src:
        z = src.read(1).astype(np.float64)
        dx, dy = src.res
    gy, gx = np.gradient(z, dy, dx)
    median = float(np.degrees(np.median(np.arctan(np.hypot(gx, gy)))))
    assert 10.0 <= median <= 30.0, f"{command}: median slope {median:.1f} deg"


def test_every_relative_link_resolves_to_a_committed_file():
    """Links of the pages (and of the committed reproduction report) point at files that exist and that
    .gitignore does not exclude, so they resolve in a checkout as well as here."""
    pages = [*PAGES, ROOT / "docs" / "paper-reproduction" / "report.md"]
    broken = []
    for page in pages:
        text = FENCE.sub("", page.read_text())
        for target in re.findall(r"\]\(([^)\s]+)\)", text):
            if re.match(r"[a-z]+:", target) or target.startswith("#"):
                continue
            path = (page.parent / target.split("#")[0]).resolve()
            ignored = subprocess.run(["git", "check-ignore", "-q", str(path)], cwd=ROOT).returncode == 0
            if not path.exists() or ignored:
                broken.append(f"{page.relative_to(ROOT)}: {target}{' (ignored by .gitignore)' if ignored else ''}")
    assert not broken, broken
