"""Sphinx configuration. Build with: sphinx-build -W -b html docs docs/_build/html"""

import skpose

project = "skpose"
author = "skpose developers"
release = version = skpose.__version__
extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.intersphinx",
    "numpydoc",
]
autosummary_generate = True
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
intersphinx_mapping = {}
exclude_patterns = ["_build"]
html_theme = "alabaster"
master_doc = "index"
