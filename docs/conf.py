"""Sphinx configuration of armrl's documentation (``sphinx-build -W -n -b html docs OUT``).

Offline by construction: the theme (furo) ships its assets, MathJax is served from the site's own
``_static/mathjax`` (sphinx-mathjax-offline), and no extension fetches an inventory. Internal
module paths are named only in ``_ext/armrl_docs.py``.
"""

import os
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
sys.path.insert(0, str(DOCS / "_ext"))
sys.path.insert(0, str(DOCS.parent))  # armrl from this tree, whatever is installed

project = "armrl"
author = "the armrl authors"
copyright = "the armrl authors, BSD-3-Clause"

extensions = [
    "myst_nb",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx-mathjax-offline",
    "sphinxarg.ext",
    "armrl_docs",
]

html_theme = "furo"
html_title = "armrl"
html_static_path = ["_static"]
html_show_search_summary = False  # no snippet fetches (a file:// page cannot make them)
exclude_patterns = [
    "_build",
    "jupyter_execute",
    "**/.ipynb_checkpoints",
    "reference/generated",
    "examples",
]
templates_path = []

# warnings as errors (-W) with every cross-reference checked; the only targets left unresolved
# are the types of NumPy, the standard library and Pinocchio in signatures, which have no
# inventory offline (intersphinx would fetch one)
nitpicky = True
nitpick_ignore = [
    ("py:class", "numpy.ndarray"),
    ("py:class", "pathlib.Path"),
    ("py:class", "collections.abc.Callable"),
    ("py:class", "pin.Model"),
    ("py:class", "np.ndarray"),  # an annotation autodoc leaves unresolved (the protocols')
    ("py:class", "pinocchio.pinocchio_pywrap_default.Model"),  # pin.Model, resolved
]

# autodoc: Google-style docstrings, the signature's types in the description
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_typehints_format = "short"
autodoc_preserve_defaults = True
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_use_ivar = False

# MyST and executed pages (myst-nb): every build runs the tutorials afresh (a cache keyed on
# their code would show old outputs after a change to armrl); their runs are short
myst_enable_extensions = ["colon_fence", "dollarmath", "amsmath", "deflist"]
myst_heading_anchors = 3
nb_execution_mode = "force"
nb_execution_timeout = 600
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_merge_streams = True
nb_kernel_rgx_aliases = {".*": "python3"}
# the tutorials' kernel: this Python's ipykernel, its start-up notice (that the kernel talks to
# this build over local TCP) not printed among the build's messages
os.environ["JUPYTER_PATH"] = os.pathsep.join(
    [str(DOCS / "_ext" / "jupyter"), *filter(None, [os.environ.get("JUPYTER_PATH")])]
)

# internal module paths named in the prose: one place, docs/_ext/armrl_docs.py
import armrl_docs  # noqa: E402

myst_enable_extensions.append("substitution")
myst_substitutions = dict(armrl_docs.MENTIONS)
