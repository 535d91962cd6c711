"""The documentation is executable and complete.

* ``test_tutorial_runs``: every ```python block of docs/tutorial.md runs, in order, in one
  namespace, from the repository root.  The tutorial's first block defines ``IMG``, the
  directory its figures are saved to; the test replaces it by a temporary directory right
  after that block, so the committed figures are not touched, and then checks that every
  figure the page shows (``![...](img/tutorial-*.png)``) was written.
* ``test_public_names_documented``: every name of ``gyricstab.__all__`` (except
  ``__version__`` and modules) has a docstring, and every function and class among them an
  "Examples" section (which ``pytest --doctest-modules gyricstab`` runs).

``python tests/test_docs.py`` runs the tutorial with ``IMG = docs/img``: it regenerates the
tutorial's figures.
"""

from __future__ import annotations

import inspect
import os
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TUTORIAL = ROOT / "docs" / "tutorial.md"
_FENCE = re.compile(r"^```python[^\n]*\n(.*?)^```[ \t]*$", re.S | re.M)
_FIGURE = re.compile(r"!\[[^\]]*\]\(img/(tutorial-[^)]+\.png)\)")


def python_blocks(path: Path = TUTORIAL) -> list[str]:
    """The ```python code blocks of a Markdown page, in order."""
    return _FENCE.findall(path.read_text(encoding="utf-8"))


def run_tutorial(img_dir: Path | None = None) -> dict:
    """Run the tutorial's blocks in one namespace from the repository root.

    ``img_dir`` replaces the tutorial's ``IMG`` after the first block (None: keep it, i.e.
    write the figures to docs/img).  Returns the namespace.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    blocks = python_blocks()
    assert blocks, f"no python blocks in {TUTORIAL}"
    namespace: dict = {"__name__": "__tutorial__"}
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        for i, code in enumerate(blocks):
            start = code.split("\n", 1)[0]
            try:
                exec(compile(code, f"{TUTORIAL.name}:block{i + 1}", "exec"), namespace)
            except Exception as err:  # name the block that failed
                raise AssertionError(
                    f"tutorial block {i + 1} ({start!r}) raised {type(err).__name__}: {err}"
                ) from err
            if i == 0:
                assert isinstance(namespace.get("IMG"), Path), (
                    "the tutorial's first block must define IMG = Path(...)"
                )
                if img_dir is not None:
                    namespace["IMG"] = Path(img_dir)
    finally:
        os.chdir(cwd)
        plt.close("all")
    return namespace


def test_tutorial_runs(tmp_path):
    run_tutorial(tmp_path)
    shown = _FIGURE.findall(TUTORIAL.read_text(encoding="utf-8"))
    assert shown, "the tutorial shows no figure"
    missing = [name for name in shown if not (tmp_path / name).is_file()]
    assert not missing, f"figures shown but not made by the tutorial's code: {missing}"
    committed = [name for name in shown if not (ROOT / "docs" / "img" / name).is_file()]
    assert not committed, f"run `python tests/test_docs.py` and commit {committed}"


def test_readme_python_example_runs():
    """README's Python example runs from the repository root and prints what it says."""
    import contextlib
    import io

    blocks = python_blocks(ROOT / "README.md")
    assert blocks
    out = io.StringIO()
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        with contextlib.redirect_stdout(out):
            for code in blocks:
                exec(compile(code, "README.md", "exec"), {"__name__": "__readme__"})
    finally:
        os.chdir(cwd)
    text = out.getvalue()
    # the comments in the example state these outputs
    assert "asymptotically_stable kelvin_tait_chetaev" in text
    assert "CONFIRMED" in text


def _public_objects():
    import gyricstab

    for name in gyricstab.__all__:
        if name == "__version__":
            continue
        obj = getattr(gyricstab, name)
        if inspect.ismodule(obj):
            continue
        yield name, obj


def test_public_names_documented():
    no_doc, no_examples = [], []
    for name, obj in _public_objects():
        # the object's own docstring: not one inherited (inspect.getdoc would look up the
        # bases) nor the signature a dataclass gets when it has none
        doc = inspect.cleandoc(obj.__doc__ or "")
        if not doc.strip() or (inspect.isclass(obj) and doc.startswith(f"{obj.__name__}(")):
            no_doc.append(name)
        elif (inspect.isclass(obj) or inspect.isfunction(obj)) and not re.search(
            r"^Examples\n-{8,}$", doc, re.M
        ):
            no_examples.append(name)
    assert not no_doc, f"public names without a docstring: {no_doc}"
    assert not no_examples, f"public functions/classes without an Examples section: {no_examples}"


if __name__ == "__main__":
    run_tutorial()
    print(
        f"ran {len(python_blocks())} blocks of {TUTORIAL.relative_to(ROOT)}; figures in docs/img/",
        file=sys.stderr,
    )


def test_offline_check_finds_remote_assets():
    """The docs build fails on a page that loads a remote script or stylesheet
    (docs/_ext/offline.py): its scanner must see them, and must not flag local assets or
    ordinary links."""
    sys.path.insert(0, str(ROOT / "docs" / "_ext"))
    try:
        import offline
    finally:
        sys.path.pop(0)
    page = ('<link rel="stylesheet" href="_static/furo.css">'
            '<script defer src="_static/mathjax/tex-chtml.js"></script>'
            '<script src="https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js"></script>'
            '<link rel="stylesheet" href="//fonts.googleapis.com/css">'
            '<a href="https://github.com/">a link</a><img src="https://x/y.png">')
    assert offline.remote_assets(page) == [
        "https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js", "//fonts.googleapis.com/css"]



_OUTPUT = re.compile(r"^```\{(gyricstab-output|tutorial-output)\} (.+)$", re.M)
_PASTED = re.compile(r"^```python[^\n]*\n(?:(?!^```).*\n)*^```[ \t]*\n\n*^```text$", re.M)


def _liveoutput():
    sys.path.insert(0, str(ROOT / "docs" / "_ext"))
    try:
        import liverun as liveoutput
    finally:
        sys.path.pop(0)
    return liveoutput


def test_shown_outputs_come_from_the_code():
    """getting-started and the tutorial show no pasted output: a tutorial block's output is
    a ``tutorial-output N`` directive naming a block that prints, never a ```text block
    right after the code (which went stale: "4 Newton iterations, 1.19e-09 N" when the run
    printed 3 and 3.17e-09)."""
    text = TUTORIAL.read_text(encoding="utf-8")
    assert not _PASTED.search(text), "a ```text block pasted after a ```python block"
    blocks = python_blocks()
    shown = [int(n) for kind, n in _OUTPUT.findall(text) if kind == "tutorial-output"]
    assert len(shown) >= 9
    for n in shown:
        assert 1 <= n <= len(blocks) and "print(" in blocks[n - 1], n
    start = (ROOT / "docs" / "getting-started.md").read_text(encoding="utf-8")
    commands = [c for kind, c in _OUTPUT.findall(start) if kind == "gyricstab-output"]
    assert "gyricstab analyze sweeps/systems/reference-antenna.toml" in commands
    assert "system: reference antenna" not in start  # the analyze output is not pasted


def test_command_output_is_what_the_command_prints(capsys):
    """The directive shows the command's stdout, run from the repository root whatever the
    working folder; a failing command fails the build instead of showing nothing."""
    import pytest

    from gyricstab import cli

    live = _liveoutput()
    line = "gyricstab analyze sweeps/systems/reference-antenna.toml"
    shown = live.run_command(line)
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        assert cli.main(line.split()[1:]) == 0
    finally:
        os.chdir(cwd)
    assert shown == capsys.readouterr().out.rstrip("\n")
    assert "Newton iterations" in shown and shown.count("45340.1 N") == 8
    with pytest.raises(RuntimeError, match="exit status 2"):
        live.run_command("gyricstab analyze sweeps/systems/no-such-file.toml")
    with pytest.raises(ValueError, match=r"expected a 'gyricstab \.\.\.' command"):
        live.run_command("rm -rf /")


def test_code_blocks_wrap_instead_of_scrolling():
    import importlib.util

    spec = importlib.util.spec_from_file_location("docs_conf", ROOT / "docs" / "conf.py")
    conf = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(conf)
    assert "wrap.css" in conf.html_css_files and "liveoutput" in conf.extensions
    css = (ROOT / "docs" / "_static" / "wrap.css").read_text(encoding="utf-8")
    assert re.search(r"\.highlight pre[^{]*\{[^}]*white-space:\s*pre-wrap", css)


def test_limits_page_is_in_the_toctree_and_names_each_omission():
    index = (ROOT / "docs" / "index.md").read_text(encoding="utf-8")
    toctree = index[index.index("{toctree}"):]
    assert "\nlimits\n" in toctree
    page = (ROOT / "docs" / "limits.md").read_text(encoding="utf-8").lower()
    for what in ("massless tethers", "first-order gravity", "rigid antenna", "drag",
                 "solar radiation pressure", "j_2", "9,600 m²", "300 km",
                 "asymptotically stable\" stops meaning"):
        assert what in page, what


def _latex(x: float, digits: int = 2) -> str:
    m, e = f"{x:.{digits - 1}e}".split("e")
    return f"{m}\\times10^{{{int(e)}}}"


def test_limits_page_numbers_are_those_its_code_prints():
    """The comparison table of docs/limits.md quotes the numbers its own code block prints
    (run at build time): pitch stiffness, damping ratio and e-folding time at 300 km."""
    live = _liveoutput()
    (out,) = live.page_outputs(ROOT / "docs" / "limits.md")
    page = (ROOT / "docs" / "limits.md").read_text(encoding="utf-8")
    stiff = float(re.search(r"\(K \+ C \+ g\)\[1, 1\] = ([\d.]+) N m/rad", out).group(1))
    zeta = float(re.search(r"pitch ([\d.e+-]+)(?:,|$)", out, re.M).group(1))
    efold = float(re.search(r"e-folding time ([\d.e+-]+) s", out).group(1))
    assert f"| {stiff:.3g} N m/rad |" in page
    assert _latex(zeta) in page and _latex(efold) in page
    assert "asymptotically_stable" in out


def test_a_docstring_citing_a_page_links_to_it():
    """docs/_ext/doclinks.py: ``docs/<page>.md`` in a docstring becomes a link to the page
    in the API reference (an existing page only; doctest lines and literals untouched)."""
    sys.path.insert(0, str(ROOT / "docs" / "_ext"))
    import doclinks

    lines = ["Schema: docs/sweeps.md#output and docs/limits.md.", ">>> 'docs/sweeps.md'",
             "``docs/sweeps.md``", "docs/not-a-page.md"]
    doclinks._process(None, "function", "f", None, {}, lines)
    assert lines[0] == ("Schema: :doc:`docs/sweeps.md#output </sweeps>` and "
                        ":doc:`docs/limits.md </limits>`.")
    assert lines[1:] == [">>> 'docs/sweeps.md'", "``docs/sweeps.md``", "docs/not-a-page.md"]
    # every page a docstring of the package cites exists (a typo would stay plain text)
    cited = set()
    for path in (ROOT / "gyricstab").rglob("*.py"):
        cited |= {m.group("page") for m in doclinks.PAGE.finditer(path.read_text())}
    assert cited and all((ROOT / "docs" / f"{p}.md").exists() for p in cited), cited
