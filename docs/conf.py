"""Sphinx configuration: napoleon docstrings, doctests, sphinx-gallery tutorials executed at build time."""
import importlib
import os
import re
import sys

sys.path.insert(0, os.path.abspath(".."))
os.environ.setdefault("MPLBACKEND", "Agg")
# The tutorials train small networks: one intra-op thread is fastest for them, and far faster than
# oversubscribed threads on a busy machine. Set before anything imports torch.
os.environ.setdefault("OMP_NUM_THREADS", "1")

project = "torchrl_grmpn"
author = "torchrl_grmpn developers"
release = "0.1.0"

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.doctest",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "sphinx_gallery.gen_gallery",
    "myst_parser",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = [
    "_build", "auto_examples/*.ipynb", "auto_examples/*.py", "**/*.zip", "tutorials/README.txt",
    "sg_execution_times.rst",
]
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_typehints = "description"
autodoc_member_order = "bysource"
autosummary_generate = False
napoleon_google_docstring = True
napoleon_numpy_docstring = False
myst_heading_anchors = 3
suppress_warnings = ["myst.header", "myst.xref_missing"]
nitpicky = False

sphinx_gallery_conf = {
    "examples_dirs": ["tutorials"],
    "gallery_dirs": ["auto_examples"],
    "filename_pattern": r"/tut_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "plot_gallery": "True",
    "within_subsection_order": "FileNameSortKey",
    "abort_on_example_error": True,
    "write_computation_times": False,  # no sg_execution_times.rst in the source tree
}

html_theme = "pydata_sphinx_theme"
html_title = "torchrl_grmpn"
html_theme_options = {"navigation_with_keys": False}


# --------------------------------------------------------------------------- hooks
# The reference pages document every object in the module that defines it
# (``torchrl_grmpn.envs.planning.GraphPlanningEnv``); docstrings link to the public path users write
# (``torchrl_grmpn.envs.GraphPlanningEnv``). ``_resolve_public_path`` maps the second to the first.


def _import_path(path: str):
    """The object at a dotted path (longest importable module prefix, then attributes), or None."""
    parts = path.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        try:
            for name in parts[cut:]:
                obj = getattr(obj, name)
        except AttributeError:
            return None
        return obj
    return None


def _resolve_public_path(app, env, node, contnode):
    target = node.get("reftarget", "")
    if node.get("refdomain") != "py" or not target.startswith("torchrl_grmpn."):
        return None
    obj = _import_path(target)
    module, qualname = getattr(obj, "__module__", None), getattr(obj, "__qualname__", None)
    if not isinstance(module, str) or not isinstance(qualname, str) or f"{module}.{qualname}" == target:
        return None
    return env.get_domain("py").resolve_xref(
        env, node["refdoc"], app.builder, node["reftype"], f"{module}.{qualname}", node, contnode
    )


# ``[*B, N]`` outside a literal reads as the start of an emphasis in reST: escape the star.
_STAR_SHAPE = re.compile(r"(?<!`)\[\*(?=\w)")


def _escape_star_shapes(app, what, name, obj, options, lines):
    if name in VERBATIM_DOCSTRINGS:
        return
    lines[:] = [_STAR_SHAPE.sub(r"[\\*", line) for line in lines]


# Docstrings whose reST is broken (reported to their owners): shown verbatim instead of failing the
# -W build. Remove a name once its docstring is fixed.
VERBATIM_DOCSTRINGS: set[str] = set()


def _verbatim_broken(app, what, name, obj, options, lines):
    if name in VERBATIM_DOCSTRINGS and lines:
        lines[:] = ["::", ""] + [f"    {line}" for line in lines] + [""]


# Two modules define ``Scene`` (prm2d and baxter). A short reference (a type hint ``Scene``) is then
# ambiguous for Sphinx's fuzzy search; prefer the target that shares the longest module prefix with
# the module the reference is written in.
def _prefer_nearest(find_obj):
    def wrapped(self, env, modname, classname, name, type, searchmode=0):
        matches = find_obj(self, env, modname, classname, name, type, searchmode)
        if len(matches) > 1 and modname:
            def shared(match):
                a, b = match[0].split("."), modname.split(".")
                n = 0
                while n < min(len(a), len(b)) and a[n] == b[n]:
                    n += 1
                return n

            best = max(shared(m) for m in matches)
            nearest = [m for m in matches if shared(m) == best]
            matches = nearest if len(nearest) == 1 else matches
        return matches

    return wrapped


def setup(app):
    from sphinx.domains.python import PythonDomain

    PythonDomain.find_obj = _prefer_nearest(PythonDomain.find_obj)
    app.connect("autodoc-process-docstring", _verbatim_broken)
    app.connect("missing-reference", _resolve_public_path)
    app.connect("autodoc-process-docstring", _escape_star_shapes)
