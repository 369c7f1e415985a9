"""Sphinx configuration of the sktactile documentation.

Build (warnings are errors, the gallery is executed)::

    SKTACTILE_QUICK=1 sphinx-build -W -b html docs docs/_build/html

``SKTACTILE_QUICK=1`` makes the examples use their small data (the CI setting);
``SKTACTILE_INTERSPHINX=1`` turns on the links to other projects' documentation, which
needs network access to download their inventories (off by default, so that an offline
``-W`` build never fails on an unreachable inventory).
"""

import os

import sktactile

os.environ.setdefault("MPLBACKEND", "Agg")

project = "sktactile"
author = "sktactile developers"
copyright = "sktactile developers"  # noqa: A001
version = release = sktactile.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.intersphinx",
    "sphinx.ext.mathjax",
    "sphinx.ext.doctest",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
]

templates_path = ["_templates"]
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store", "**/*.ipynb", "**.py", "**.md5",
                    "**.pickle", "**.zip", "auto_examples/*.json"]
source_suffix = {".rst": "restructuredtext"}
root_doc = "index"
default_role = "literal"
pygments_style = "sphinx"

# -- API reference -----------------------------------------------------------------------
autosummary_generate = True
autosummary_imported_members = True
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
numpydoc_validation_checks = set()

# -- intersphinx: only with network (SKTACTILE_INTERSPHINX=1) -----------------------------
_INTERSPHINX = {
    "python": ("https://docs.python.org/3", None),
    "numpy": ("https://numpy.org/doc/stable", None),
    "scipy": ("https://docs.scipy.org/doc/scipy", None),
    "sklearn": ("https://scikit-learn.org/stable", None),
    "matplotlib": ("https://matplotlib.org/stable", None),
    "librosa": ("https://librosa.org/doc/latest", None),
    "optuna": ("https://optuna.readthedocs.io/en/stable", None),
    "mujoco": ("https://mujoco.readthedocs.io/en/stable", None),
    "joblib": ("https://joblib.readthedocs.io/en/stable", None),
}
intersphinx_mapping = _INTERSPHINX if os.environ.get("SKTACTILE_INTERSPHINX") == "1" else {}
intersphinx_timeout = 10

# -- example gallery ---------------------------------------------------------------------
sphinx_gallery_conf = {
    "examples_dirs": ["../examples"],
    "gallery_dirs": ["auto_examples"],
    "filename_pattern": r"/plot_",
    "ignore_pattern": r"__init__\.py",
    "within_subsection_order": "FileNameSortKey",
    "subsection_order": [
        "../examples/esn",
        "../examples/tactile",
        "../examples/datasets",
        "../examples/forecasting",
        "../examples/model_selection",
        "../examples/fusion",
        "../examples/slip",
        "../examples/io",
    ],
    "abort_on_example_error": True,
    "only_warn_on_example_error": False,
    "remove_config_comments": True,
    "download_all_examples": False,
    "show_memory": False,
    "min_reported_time": 1,
    "matplotlib_animations": False,
    "image_scrapers": ("matplotlib",),
    "reset_modules": ("matplotlib",),
    "plot_gallery": "True",
    "write_computation_times": True,
    "doc_module": ("sktactile",),
    "backreferences_dir": "gen_modules/backreferences",
    "inspect_global_variables": True,
    "capture_repr": (),
}

# -- HTML --------------------------------------------------------------------------------
html_theme = "pydata_sphinx_theme"
html_title = f"sktactile {release}"
html_static_path = []
html_theme_options = {
    "navigation_with_keys": False,
    "show_prev_next": False,
    "header_links_before_dropdown": 7,
    "secondary_sidebar_items": ["page-toc"],
}
html_sidebars = {"**": ["sidebar-nav-bs"], "index": []}
html_show_sourcelink = False
html_copy_source = False


# -- docstring fix-ups -------------------------------------------------------------------
# numpydoc types such as ``ndarray of shape (n_reservoir, n_features_in_)`` end a word in
# "_", which reStructuredText reads as a hyperlink reference ("Unknown target name").
# Escape that underscore in the type part of "name : type" lines before numpydoc parses
# the docstring (scikit-learn writes such names in backquotes; this keeps the source
# docstrings readable as they are).
import re  # noqa: E402

_TYPE_LINE = re.compile(r"^(\s*[\w*, \\]+ : )(.*)$")
_TRAILING_UNDERSCORE = re.compile(r"(?<![`\\\w])([A-Za-z]\w*?)_(?=[\s,)\]]|$)")


def _escape_type_underscores(app, what, name, obj, options, lines):
    for i, line in enumerate(lines):
        m = _TYPE_LINE.match(line)
        if m and "`" not in m.group(2):
            lines[i] = m.group(1) + _TRAILING_UNDERSCORE.sub(r"\1\\_", m.group(2))


_REQUEST_METHOD = re.compile(r"^set_\w+_request$")


def _skip_foreign_members(app, what, name, obj, skip, options):
    """Document sktactile's own methods only, not those scikit-learn or optuna generate
    (``set_fit_request`` ... of metadata routing, whose docstrings link into
    scikit-learn's own documentation)."""
    if _REQUEST_METHOD.match(name):
        return True
    module = getattr(obj, "__module__", None) or ""
    if module.startswith(("sklearn.", "optuna.")):
        return True
    return None


def setup(app):
    app.connect("autodoc-process-docstring", _escape_type_underscores, priority=100)
    app.connect("autodoc-skip-member", _skip_foreign_members)
