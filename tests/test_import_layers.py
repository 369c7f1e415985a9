"""The import directions of docs/design.rst hold in the code.

The imports of every module of the package are read with ``ast`` (no import runs):
imports at module level run when the module is imported and must follow the layer table;
imports inside functions may reach further (e.g. ``io`` builds a layout on demand), but
never from the core layers to datasets, experiments, plotting, mujoco or matplotlib.
"""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "sktactile"

# docs/design.rst, "Import directions": subpackage -> the sktactile subpackages its
# module-level imports may name (besides itself).
ALLOWED = {
    "__main__": None,  # everything
    "_demo": None,
    "experiments": None,
    "datasets": {"preprocessing", "utils"},
    "plotting": {"preprocessing", "utils"},
    "control": {"preprocessing", "utils"},
    "baselines": {"esn", "linear_model", "exceptions", "utils"},
    "fusion": {"esn", "preprocessing", "utils"},
    "esn": {"exceptions", "linear_model", "utils"},
    "linear_model": {"utils"},
    "pipeline": {"utils"},
    "lsl": {"utils"},
    "nvar": {"baselines", "esn", "utils"},
    "sktime": {"preprocessing", "utils"},
    "ensemble": {"esn", "utils"},
    "model_selection": {"exceptions", "utils"},
    "metrics": {"preprocessing", "exceptions", "utils"},
    "io": {"preprocessing", "exceptions", "utils"},
    "preprocessing": {"utils"},
    "utils": set(),
    "exceptions": set(),
}
CORE = ("esn", "preprocessing", "model_selection", "metrics", "control")
NEVER_FROM_CORE = {"sktactile.datasets", "sktactile.experiments", "sktactile.plotting",
                   "mujoco", "matplotlib"}
HEAVY = {"librosa", "mujoco", "optuna", "matplotlib", "numba", "torch"}
# module -> heavy packages it may import at module level, and why
HEAVY_AT_IMPORT = {
    # loaded lazily by sktactile.model_selection (PEP 562): PSOSampler subclasses optuna's
    "sktactile.model_selection._sampler": {"optuna"},
    # the Numba kernels' own module, imported by the ESN on first use (Numba's disk cache
    # needs module-level functions)
    "sktactile.esn._kernels": {"numba"},
    # the streams' interval kernels, imported by a stream with intervals on first use
    "sktactile.utils._conformal_kernels": {"numba"},
    # the sectioner's one-frame kernel, imported by TekscanSectioner.stream on first use
    "sktactile.preprocessing._frame_kernels": {"numba"},
}


def _modules():
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        yield ".".join(parts), path


def _imports(name, path):
    """(imported module, at module level?) for every import statement of a module."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    top_level = set()
    for node in tree.body:
        top_level.add(id(node))
        if isinstance(node, ast.If | ast.Try):  # module-level guards
            for sub in ast.walk(node):
                top_level.add(id(sub))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                module = f"{base}.{node.module}" if node.module else base
            else:
                module = node.module
            names = [module] + [f"{module}.{alias.name}" for alias in node.names]
        else:
            continue
        for imported in names:
            yield imported, id(node) in top_level


def _layer(module):
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None


MODULES = list(_modules())


@pytest.mark.parametrize("name, path", MODULES, ids=[name for name, _ in MODULES])
def test_module_level_imports_follow_the_layers(name, path):
    layer = _layer(name)
    allowed = ALLOWED.get(layer, set()) if layer is not None else None
    for imported, at_import in _imports(name, path):
        root = imported.split(".")[0]
        if at_import and root in HEAVY:
            assert root in HEAVY_AT_IMPORT.get(name, ()), (
                f"{name} imports {root} at import time (import it inside the function)")
        if not imported.startswith("sktactile.") or allowed is None:
            continue
        target = _layer(imported)
        if at_import and target != layer and target in ALLOWED:
            assert target in allowed, (
                f"{name} imports {imported} at import time: {layer} may import "
                f"{sorted(allowed)} only (docs/design.rst, Import directions)")


@pytest.mark.parametrize("name, path", [(n, p) for n, p in MODULES if _layer(n) in CORE],
                         ids=[n for n, _ in MODULES if _layer(n) in CORE])
def test_core_never_imports_datasets_experiments_plotting_or_simulators(name, path):
    for imported, _ in _imports(name, path):
        for banned in NEVER_FROM_CORE:
            assert not (imported == banned or imported.startswith(banned + ".")), (
                f"{name} imports {imported}, even inside a function")


def test_the_table_covers_every_subpackage():
    layers = {_layer(name) for name, _ in MODULES} - {None}
    assert layers <= set(ALLOWED), layers - set(ALLOWED)


def test_relative_and_absolute_imports_are_read():
    found = dict(_imports("sktactile.preprocessing._sectioner",
                          PACKAGE / "preprocessing" / "_sectioner.py"))
    assert found["sktactile.preprocessing._layout"] is True
    assert found["sktactile.utils._sklearn_compat"] is True
