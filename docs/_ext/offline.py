"""The built documentation reads offline: no page may load a remote script or stylesheet.

At the end of an HTML build every page is scanned; a ``<script src=...>`` or
``<link rel="stylesheet" href=...>`` (or a preload of a font or script) that points off the
site (``http:``, ``https:`` or protocol-relative ``//``) fails the build, naming the page and
the address.  Equations are rendered by a MathJax copy shipped with the site
(``sphinx-mathjax-offline``), not by a CDN.
"""

from __future__ import annotations

import pathlib
from html.parser import HTMLParser

REMOTE = ("http://", "https://", "//")


class _Collector(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.found: list[str] = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "script":
            url = a.get("src") or ""
        elif tag == "link" and (a.get("rel") or "") in ("stylesheet", "preload", "modulepreload"):
            url = a.get("href") or ""
        else:
            return
        if url.startswith(REMOTE):
            self.found.append(url)


def remote_assets(html: str) -> list[str]:
    """The remote script and stylesheet addresses an HTML page loads.

    >>> remote_assets('<script src="_static/a.js"></script>'
    ...               '<script src="https://cdn.example/mathjax.js"></script>'
    ...               '<link rel="stylesheet" href="//fonts.example/f.css">'
    ...               '<a href="https://example.org/paper">a link is fine</a>')
    ['https://cdn.example/mathjax.js', '//fonts.example/f.css']
    """
    parser = _Collector()
    parser.feed(html)
    return parser.found


def check_offline(app, exc) -> None:
    if exc is not None or app.builder.format != "html":
        return
    bad = []
    for page in sorted(pathlib.Path(app.outdir).rglob("*.html")):
        for url in remote_assets(page.read_text(encoding="utf-8", errors="replace")):
            bad.append(f"{page.relative_to(app.outdir)}: {url}")
    if bad:
        from sphinx.errors import ExtensionError  # here: the scanner is tested without Sphinx

        raise ExtensionError("pages load remote assets (the docs must read offline):\n  "
                             + "\n  ".join(bad))


def setup(app):
    # after sphinx-mathjax-offline's own build-finished handler has copied MathJax
    app.connect("build-finished", check_offline, priority=900)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
