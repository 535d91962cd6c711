"""The code behind docs/_ext/liveoutput.py: run a gyricstab command or a page's python
blocks and return what they printed.  Kept apart from the Sphinx directives (which need
docutils and Sphinx) so that tests/test_docs.py checks it with the test dependencies only.
"""


from __future__ import annotations

import contextlib
import io
import os
import pathlib
import shlex
import sys
import tempfile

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
