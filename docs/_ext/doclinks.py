"""Sphinx extension: a docstring that cites a page (``docs/limits.md``) links to it.

Docstrings name the documentation's pages by their file, which reads well in ``help()`` and
in an editor; in the built API reference the citation becomes a link to the page.  Only
pages that exist are linked; code lines (doctests) and literals are left as written.
"""

from __future__ import annotations

import pathlib
import re

DOCS = pathlib.Path(__file__).resolve().parents[1]
# docs/<page>.md, optionally with #anchor; not inside a longer path or a ``literal``
PAGE = re.compile(r"(?<![\w/.`])docs/(?P<page>[a-z][a-z0-9_-]*)\.md(?P<anchor>#[\w-]+)?(?!`)")


def link_pages(text: str) -> str:
    """``text`` with each cited page that exists as a ``:doc:`` link.

    >>> link_pages("see docs/limits.md for why")
    'see :doc:`docs/limits.md </limits>` for why'
    >>> link_pages("docs/no-such-page.md stays")
    'docs/no-such-page.md stays'
    """
    def sub(m: re.Match) -> str:
        page = m.group("page")
        if not (DOCS / f"{page}.md").exists():
            return m.group(0)
        return f":doc:`{m.group(0)} </{page}>`"

    return PAGE.sub(sub, text)


def _process(app, what, name, obj, options, lines) -> None:
    for i, line in enumerate(lines):
        stripped = line.lstrip()
        if stripped.startswith((">>>", "...")) or "``" in line:
            continue
        lines[i] = link_pages(line)


def setup(app):
    app.connect("autodoc-process-docstring", _process)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
