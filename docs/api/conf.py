"""Sphinx configuration of dzsym's API reference, generated from the numpydoc docstrings.

Built in CI with warnings as errors: ``sphinx-build -W -b html docs/api build/api``.
"""

import dzsym

project = "dzsym"
release = version = dzsym.__version__
extensions = ["sphinx.ext.autodoc", "numpydoc"]
autodoc_default_options = {"members": True, "member-order": "bysource"}
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
html_theme = "alabaster"
exclude_patterns = ["_build"]
