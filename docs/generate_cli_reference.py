"""Write docs/cli.md, the reference of every ``anisoterrain`` command and option, from the click command tree.

The page is generated, never edited by hand: each command's usage line, its help text and a table of its
arguments and options (flags, type, default and help, as ``--help`` shows them). ``tests/test_docs_cli.py``
fails when the committed page differs from what this script writes now, so a new option is documented
the moment it exists.

Usage::

    python docs/generate_cli_reference.py           # write docs/cli.md
    python docs/generate_cli_reference.py --check   # exit 1 when docs/cli.md is stale
"""

from __future__ import annotations

import argparse
import inspect
import sys
from pathlib import Path

import click

ROOT = Path(__file__).resolve().parent.parent
PAGE = ROOT / "docs" / "cli.md"

HEADER = """# The command line

Every `anisoterrain` command with all its arguments and options, generated from the commands themselves by
`python docs/generate_cli_reference.py` (a test fails when this page is stale). `anisoterrain COMMAND --help`
prints the same. A bad value is one line on stderr (`anisoterrain: error: ...`) and exit status 2; outputs
are written whole or not at all, and an existing one is replaced only with `--force`.
"""


def commands(group, ctx):
    """``(path, command, context)`` of every command below ``group``, depth first, in --help's order."""
    out = []
    for name in group.list_commands(ctx):
        command = group.get_command(ctx, name)
        sub = click.Context(command, info_name=name, parent=ctx)
        out.append((sub.command_path, command, sub))
        if isinstance(command, click.Group):
            out += commands(command, sub)
    return out


def _cell(text):
    return " ".join(str(text).split()).replace("|", "\\|")


def help_text(command):
    """The command's help as Markdown: paragraphs as text, click's ``\\b`` blocks (examples) as text blocks."""
    doc = inspect.cleandoc(command.help or "")
    parts = []
    for paragraph in doc.split("\n\n"):
        if paragraph.startswith("\b\n"):
            parts.append("```text\n" + paragraph[2:].rstrip() + "\n```")
        else:
            parts.append(" ".join(paragraph.split()))
    return "\n\n".join(parts)


def parameter_rows(command, ctx):
    """One Markdown table row per argument and option, as ``--help`` describes them."""
    rows = []
    for param in command.get_params(ctx):
        if isinstance(param, click.Argument):
            rows.append(f"| `{_cell(param.make_metavar(ctx))}` | argument{'' if param.required else ' (optional)'} |")
        elif (record := param.get_help_record(ctx)) is not None:
            flags, description = record
            rows.append(f"| `{_cell(flags)}` | {_cell(description)} |")
    return rows


def section(path, command, ctx):
    pieces = " ".join(command.collect_usage_pieces(ctx))
    lines = [f"## {path}", "", "```text", f"{path} {pieces}".rstrip(), "```", "", help_text(command), ""]
    rows = parameter_rows(command, ctx)
    if rows:
        lines += ["| argument or option | description |", "|---|---|", *rows, ""]
    return "\n".join(lines)


def reference():
    """The text of docs/cli.md."""
    from anisoterrain.cli import cli

    root = click.Context(cli, info_name="anisoterrain", **cli.context_settings)
    body = [section("anisoterrain", cli, root)]
    body += [section(path, command, ctx) for path, command, ctx in commands(cli, root)]
    return HEADER + "\n" + "\n".join(body).rstrip() + "\n"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 when docs/cli.md is stale")
    args = parser.parse_args(argv)
    text = reference()
    if args.check:
        if not PAGE.exists() or PAGE.read_text() != text:
            print("docs/cli.md is stale: run python docs/generate_cli_reference.py", file=sys.stderr)
            return 1
        return 0
    PAGE.write_text(text)
    print(f"wrote {PAGE.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
