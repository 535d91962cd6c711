"""``.. gyricstab-cli::`` — the CLI reference, generated from the argument parser itself."""

from __future__ import annotations

import argparse

from docutils import nodes
from sphinx.util.docutils import SphinxDirective


class CliReference(SphinxDirective):
    """Render ``gyricstab --help`` and every subcommand's help as literal blocks."""

    has_content = False

    def run(self):
        from gyricstab.cli import build_parser

        parser = build_parser()
        parser.prog = "gyricstab"
        out = [nodes.literal_block(text=_help(parser))]
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        for name, p in sub.choices.items():
            section = nodes.section(ids=[f"cli-{name}"])
            section += nodes.title(text=f"gyricstab {name}")
            section += nodes.literal_block(text=_help(p))
            out.append(section)
        return out


def _help(parser: argparse.ArgumentParser) -> str:
    import os

    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = "88"
    try:
        return parser.format_help()
    finally:
        if old is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = old


def setup(app):
    app.add_directive("gyricstab-cli", CliReference)
    return {"parallel_read_safe": True, "version": "1"}
