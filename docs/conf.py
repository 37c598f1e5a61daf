"""Sphinx configuration.

Build (from the repository root; zero warnings is the standard)::

    sphinx-build -W --keep-going -b html docs docs/_build/html
"""

import skpose

project = "skpose"
author = "skpose developers"
copyright = "skpose developers"
release = version = skpose.__version__
extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.intersphinx",
    "numpydoc",
]
templates_path = ["_templates"]
autosummary_generate = True
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
# intersphinx stays empty so the build needs no network.
intersphinx_mapping = {}
exclude_patterns = ["_build", "_templates"]
html_theme = "alabaster"
master_doc = "index"


# Autosummary cuts a summary at the first ". " unless it ends in a known
# abbreviation; the docstrings cite "Sec. 3.2", "Eq. 3" and "Fig. 6".
import sphinx.ext.autosummary as _autosummary  # noqa: E402

_autosummary.WELL_KNOWN_ABBREVIATIONS = (*_autosummary.WELL_KNOWN_ABBREVIATIONS, "Sec.", "Eq.", "Fig.")


def _defined_in(obj):
    target = getattr(obj, "fget", None) or getattr(obj, "__func__", None) or obj
    return getattr(target, "__module__", None) or ""


def _skip_member(app, what, name, obj, skip, options):
    # Class pages show what skpose defines (including what it inherits from its
    # private bases). Members inherited from scikit-learn (get_params, score,
    # set_output, set_<method>_request, ...; see guide/tuning for routing) and
    # from builtins (a NamedTuple's field aliases and tuple methods) are left to
    # their own documentation: their docstrings point to sklearn's labels.
    if what == "class" and not _defined_in(obj).startswith("skpose"):
        return True
    return skip


def setup(app):
    app.connect("autodoc-skip-member", _skip_member)
