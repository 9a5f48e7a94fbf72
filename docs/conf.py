"""Sphinx configuration of neurocoach's documentation site (``make docs``)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
os.environ.setdefault("MUJOCO_GL", "egl")

import neurocoach  # noqa: E402

project = "neurocoach"
author = "the neurocoach developers"
copyright = "2026, the neurocoach developers"
release = version = neurocoach.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "myst_parser",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build", "README.md"]
root_doc = "index"

# API reference: one page per module, generated from the docstrings (numpydoc)
autosummary_generate = True
autosummary_imported_members = False
# a module's page holds what the module defines; a package's re-exports are documented
# where they are defined
autodoc_default_options = {"members": True, "show-inheritance": True,
                           "ignore-module-all": True}
templates_path = ["_templates"]
autodoc_typehints = "none"  # numpydoc's sections carry the types and shapes
autodoc_member_order = "bysource"
autodoc_inherit_docstrings = False  # a library's own docstrings are its to document


def _skip_library_members(app, what, name, obj, skip, options):
    """Leave out scikit-learn's generated metadata-routing setters (set_*_request)."""
    if name.startswith("set_") and name.endswith("_request"):
        return True
    return skip


def setup(app):
    app.connect("autodoc-skip-member", _skip_library_members)

numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath"]

html_theme = "pydata_sphinx_theme"
html_title = "neurocoach"
html_theme_options = {"navigation_with_keys": False, "show_toc_level": 2}
