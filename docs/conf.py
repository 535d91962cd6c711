"""Sphinx configuration of the gyricstab documentation (built with -W: warnings are errors)."""

import pathlib
import sys

HERE = pathlib.Path(__file__).parent
sys.path.insert(0, str(HERE / "_ext"))

import gyricstab  # noqa: E402

project = "gyricstab"
author = "gyricstab developers"
copyright = "2026, gyricstab developers"
version = release = gyricstab.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx-mathjax-offline",  # MathJax shipped with the site, not loaded from a CDN
    "sphinx.ext.intersphinx",
    "numpydoc",
    "myst_parser",
    "cliref",
    "measured",
    "offline",
    "liveoutput",  # outputs shown in the pages, printed by the code at build time
    "doclinks",  # docstrings that cite docs/<page>.md link to the page
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "_ext", "_templates"]
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence"]
myst_heading_anchors = 3

autosummary_generate = True
templates_path = ["_templates"]
autodoc_default_options = {"members": True, "inherited-members": False}
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

intersphinx_mapping = {}

html_theme = "furo"
html_title = f"gyricstab {release}"
html_static_path = ["_static"]
html_css_files = ["wrap.css"]  # code and output blocks wrap (no sideways scrolling)
suppress_warnings = ["myst.header"]
