"""Outputs shown in the documentation, produced by the code when the documentation is built.

Two directives, so that no page shows pasted output that the code no longer prints:

* ``gyricstab-output`` with a command line (``gyricstab analyze FILE``): runs the command
  in-process (:func:`gyricstab.cli.main`, from the repository root) and shows what it printed
  on stdout, as a literal block;
* ``tutorial-output`` with a number ``N``: shows what the tutorial's ``N``-th ```python block
  (1-based) printed.  The tutorial's blocks are run once per build, in order, in one namespace
  (as ``tests/test_docs.py`` runs them), with its figures written to a temporary folder;
* ``page-output`` with a number ``N``: the same for the ``N``-th ```python block of the page
  the directive is on (a page without figures).

Both are offline and deterministic (the package's computations are; timings printed by a
block are the one exception, and the tutorial prints none that a page shows).
"""

from __future__ import annotations

import contextlib
import io
import os
import pathlib
import shlex
import sys
import tempfile

from docutils import nodes
from sphinx.util.docutils import SphinxDirective

ROOT = pathlib.Path(__file__).resolve().parents[2]
_TUTORIAL: list[str] | None = None


def _in_root(fn):
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        return fn()
    finally:
        os.chdir(cwd)


def run_command(line: str) -> str:
    """What ``gyricstab ...`` prints on stdout, run in-process from the repository root."""
    from gyricstab import cli

    argv = shlex.split(line)
    if argv[:1] != ["gyricstab"]:
        raise ValueError(f"gyricstab-output {line!r}: expected a 'gyricstab ...' command")
    out = io.StringIO()

    def run():
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
            code = cli.main(argv[1:])
        if code not in (0, None):
            raise RuntimeError(f"gyricstab-output {line!r}: exit status {code}")

    _in_root(run)
    return out.getvalue().rstrip("\n")


_PAGES: dict[str, list[str]] = {}


def page_outputs(path) -> list[str]:
    """The stdout of each ```python block of a Markdown page, run in order in one namespace
    from the repository root (once per process and page)."""
    key = str(pathlib.Path(path).resolve())
    if key not in _PAGES:
        sys.path.insert(0, str(ROOT / "tests"))
        try:
            from test_docs import python_blocks
        finally:
            sys.path.pop(0)
        namespace: dict = {"__name__": "__page__"}
        outs = []

        def run():
            for i, code in enumerate(python_blocks(pathlib.Path(key))):
                buf = io.StringIO()
                with contextlib.redirect_stdout(buf):
                    exec(compile(code, f"{pathlib.Path(key).name}:block{i + 1}", "exec"),
                         namespace)
                outs.append(buf.getvalue().rstrip("\n"))

        _in_root(run)
        _PAGES[key] = outs
    return _PAGES[key]


def tutorial_outputs() -> list[str]:
    """The stdout of each ```python block of docs/tutorial.md (run once per process)."""
    global _TUTORIAL
    if _TUTORIAL is None:
        sys.path.insert(0, str(ROOT / "tests"))
        try:
            from test_docs import python_blocks
        finally:
            sys.path.pop(0)
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        outs = []
        namespace: dict = {"__name__": "__tutorial__"}
        with tempfile.TemporaryDirectory() as img:
            def run():
                for i, code in enumerate(python_blocks()):
                    buf = io.StringIO()
                    with contextlib.redirect_stdout(buf):
                        exec(compile(code, f"tutorial.md:block{i + 1}", "exec"), namespace)
                    if i == 0:
                        namespace["IMG"] = pathlib.Path(img)
                    outs.append(buf.getvalue().rstrip("\n"))
            try:
                _in_root(run)
            finally:
                plt.close("all")
        _TUTORIAL = outs
    return _TUTORIAL


class CommandOutput(SphinxDirective):
    """``gyricstab-output``: the stdout of a gyricstab command."""

    required_arguments = 1
    final_argument_whitespace = True
    has_content = False

    def run(self):
        text = run_command(self.arguments[0])
        return [nodes.literal_block(text=text, language="text")]


class TutorialOutput(SphinxDirective):
    """``tutorial-output N``: the stdout of the tutorial's N-th python block."""

    required_arguments = 1
    has_content = False

    def run(self):
        n = int(self.arguments[0])
        outs = tutorial_outputs()
        if not 1 <= n <= len(outs):
            raise self.error(f"tutorial-output {n}: the tutorial has {len(outs)} python blocks")
        return [nodes.literal_block(text=outs[n - 1], language="text")]


class PageOutput(SphinxDirective):
    """``page-output N``: the stdout of this page's N-th python block."""

    required_arguments = 1
    has_content = False

    def run(self):
        n = int(self.arguments[0])
        outs = page_outputs(self.env.doc2path(self.env.docname))
        if not 1 <= n <= len(outs):
            raise self.error(f"page-output {n}: the page has {len(outs)} python blocks")
        return [nodes.literal_block(text=outs[n - 1], language="text")]


def setup(app):
    app.add_directive("gyricstab-output", CommandOutput)
    app.add_directive("tutorial-output", TutorialOutput)
    app.add_directive("page-output", PageOutput)
    return {"parallel_read_safe": True, "version": "1"}
