"""Every command-line option is documented: docs/cli.md is generated from the click command tree by
docs/generate_cli_reference.py and must equal what the script writes now; hand-written synopses list
every option of their command."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import click
import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def generator():
    spec = importlib.util.spec_from_file_location("generate_cli_reference", ROOT / "docs" / "generate_cli_reference.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def tree(generator):
    from anisoterrain.cli import cli

    root = click.Context(cli, info_name="anisoterrain", **cli.context_settings)
    return generator.commands(cli, root)


def test_committed_reference_is_current(generator):
    assert generator.PAGE.read_text() == generator.reference(), "run python docs/generate_cli_reference.py"


def test_every_option_of_every_command_is_in_its_section(tree):
    page = (ROOT / "docs" / "cli.md").read_text()
    sections = dict(re.findall(r"^## (anisoterrain[^\n]*)\n(.*?)(?=^## |\Z)", page, flags=re.M | re.S))
    assert len(tree) >= 15, [path for path, _, _ in tree]
    missing = []
    for path, command, ctx in tree:
        text = sections.get(path, "")
        flags = [flag for p in command.get_params(ctx) if isinstance(p, click.Option) for flag in p.opts]
        missing += [f"{path} {flag}" for flag in flags if not re.search(rf"`[^`]*{re.escape(flag)}\b", text)]
    assert not missing, missing


def test_readme_and_commands_link_the_reference():
    assert "docs/cli.md" in (ROOT / "README.md").read_text()


def test_synopses_list_every_option(tree):
    """A ``text`` block whose first line is ``anisoterrain CMD ... [--option ...]`` is a synopsis: it names
    every option of CMD (the help flag aside)."""
    from test_docs_commands import PAGES, fenced_blocks

    commands = {path: (command, ctx) for path, command, ctx in tree}
    checked, missing = 0, []
    for page in (p for p in PAGES if p.name != "cli.md"):  # the generated reference has its own test
        for language, line, body in fenced_blocks(page.read_text()):
            first = body.split("\n", 1)[0]
            if language != "text" or not first.startswith("anisoterrain ") or "[" not in first:
                continue
            words = first.split()
            path = max((p for p in commands if words[: len(p.split())] == p.split()), key=len, default=None)
            assert path is not None, f"{page.name}:{line}: {first}"
            command, ctx = commands[path]
            checked += 1
            for param in command.get_params(ctx):
                if isinstance(param, click.Option) and "--help" not in param.opts:
                    if not any(re.search(rf"{re.escape(flag)}\b", body) for flag in param.opts):
                        missing.append(f"{page.name}:{line}: {path} {param.opts[-1]}")
    assert checked, "docs/sar.md has a synopsis"
    assert not missing, missing
