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

from docutils import nodes
from liverun import page_outputs, run_command, tutorial_outputs
from sphinx.util.docutils import SphinxDirective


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
