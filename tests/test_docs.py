"""The documentation agrees with the code: every public name in the API reference, every
referenced label defined, every example folder and page in place.

These tests read files only (no Sphinx build): the build itself is
``SKTACTILE_QUICK=1 sphinx-build -W -b html docs docs/_build/html``.
"""

import ast
import importlib
import re
from pathlib import Path

import numpy as np
import pytest

import sktactile

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
EXAMPLES = ROOT / "examples"
API = DOCS / "api.rst"

pytestmark = pytest.mark.skipif(not API.exists(), reason="no docs/ in this checkout")

_KNOWN = ("datasets", "esn", "experiments", "fusion", "io", "metrics", "model_selection",
          "preprocessing", "utils")
PUBLIC_MODULES = sorted(set(getattr(sktactile, "_submodules", _KNOWN)) | {"plotting"})


def _public_names():
    out = []
    for name in PUBLIC_MODULES:
        module = importlib.import_module(f"sktactile.{name}")
        out.extend((name, n) for n in getattr(module, "__all__", ()))
    return out


def _api_sections():
    """Module -> names documented in its section of api.rst (autosummary or ``name``)."""
    text = API.read_text(encoding="utf-8")
    sections = {}
    for block in re.split(r"^\.\. currentmodule:: ", text, flags=re.M)[1:]:
        module, _, body = block.partition("\n")
        body = re.split(r"^\.\. _api_", body, flags=re.M)[0]
        names = set(re.findall(r"^   ([A-Za-z_]\w*)\s*$", body, flags=re.M))
        names |= set(re.findall(r"^``([A-Za-z_]\w*)``\s*$", body, flags=re.M))
        sections[module.strip()] = names
    return sections


def _rst_files():
    generated = {"_build", "gen_modules", "auto_examples", "_templates"}
    return [p for p in DOCS.rglob("*.rst")
            if not generated & set(p.relative_to(DOCS).parts) and p.name != "sg_execution_times.rst"]


def test_api_sections_are_parsed():
    sections = _api_sections()
    assert "sktactile.esn" in sections
    assert {"ESNRegressor", "ESNStream"} <= sections["sktactile.esn"]
    assert "MATERIALS" in sections["sktactile.datasets"]


@pytest.mark.parametrize("module, name", _public_names(), ids=lambda v: str(v))
def test_every_public_name_is_in_the_api_reference(module, name):
    sections = _api_sections()
    assert f"sktactile.{module}" in sections, (
        f"docs/api.rst has no section (currentmodule) for sktactile.{module}"
    )
    assert name in sections[f"sktactile.{module}"], (
        f"sktactile.{module}.{name} is public (in __all__) but not in docs/api.rst"
    )


def test_every_documented_name_exists():
    for module, names in _api_sections().items():
        mod = importlib.import_module(module)
        public = set(getattr(mod, "__all__", ()))
        for name in names:
            assert name in public, f"docs/api.rst lists {module}.{name}, not in its __all__"
            assert hasattr(mod, name)


def _labels():
    labels = set()
    for path in _rst_files() + list(ROOT.glob("sktactile/**/*.rst")):
        labels |= set(re.findall(r"^\.\. _([\w-]+):\s*$", path.read_text(encoding="utf-8"),
                                 flags=re.M))
    for readme in EXAMPLES.rglob("README.txt"):
        labels |= set(re.findall(r"^\.\. _([\w-]+):", readme.read_text(), flags=re.M))
    return labels


def _refs(text):
    refs = set()
    for m in re.finditer(r":ref:`([^`]+)`", text):
        target = m.group(1)
        target = re.search(r"<([^>]+)>", target).group(1) if "<" in target else target
        if not target.startswith("sphx_glr_"):
            refs.add(target.strip())
    return refs


def test_every_ref_in_docs_and_docstrings_has_a_label():
    labels = _labels()
    sources = _rst_files() + list(ROOT.glob("sktactile/**/*.py")) + list(EXAMPLES.rglob("*.py"))
    missing = {}
    for path in sources:
        for ref in _refs(path.read_text(encoding="utf-8")) - labels:
            missing.setdefault(ref, []).append(str(path.relative_to(ROOT)))
    assert not missing, f"undefined :ref: targets: {missing}"


def test_every_page_is_in_a_toctree():
    text = "\n".join(p.read_text(encoding="utf-8") for p in _rst_files())
    entries = set(re.findall(r"^   ([\w/]+)\s*$", text, flags=re.M))
    for page in _rst_files():
        rel = page.relative_to(DOCS).with_suffix("").as_posix()
        if rel == "index":
            continue
        assert rel in entries or rel.split("/")[-1] in entries, f"{rel}.rst is in no toctree"


def test_user_guide_equations_name_the_parameters_of_the_code():
    """The ESN page documents the parameters ESNRegressor really has."""
    from sktactile.esn import ESNRegressor

    page = (DOCS / "user_guide" / "esn.rst").read_text(encoding="utf-8")
    for param in ("n_reservoir", "spectral_radius", "leak_rate", "input_scaling", "alpha",
                  "noise", "connectivity", "n_warmup", "horizon", "time_constants"):
        assert param in ESNRegressor().get_params()
        assert f"``{param}``" in page, f"user_guide/esn.rst does not mention {param}"


def _examples():
    return sorted(EXAMPLES.glob("*/plot_*.py"))


def test_example_folders_have_readmes():
    assert (EXAMPLES / "README.txt").exists()
    folders = {p.parent for p in _examples()}
    assert folders, "no example found"
    for folder in folders:
        assert (folder / "README.txt").exists(), f"{folder} has no README.txt"


@pytest.mark.parametrize("path", _examples(), ids=lambda p: p.name)
def test_examples_have_a_title_block_and_cells(path):
    source = path.read_text(encoding="utf-8")
    doc = ast.get_docstring(ast.parse(source))
    assert doc, f"{path.name} has no module docstring"
    lines = doc.strip().splitlines()
    assert set(lines[0]) == {"="} and set(lines[2]) == {"="}, "title block missing"
    assert len(lines[0]) >= len(lines[1].strip()), "title overline shorter than the title"
    assert source.count("# %%") >= 3, "examples are split into # %% cells"
    assert "Interpretation" in source, "examples end with an interpretation"


def _python_blocks(page):
    text = (DOCS / page).read_text(encoding="utf-8")
    blocks = re.findall(r"^\.\. code-block:: python\n\n((?:   .*\n|\n)+)", text, flags=re.M)
    return [re.sub(r"^   ", "", b, flags=re.M) for b in blocks]


@pytest.mark.slow  # fetch_bottle_rotation simulates the scene
def test_index_example_runs(tmp_path, monkeypatch):
    """The front page's code runs as written and forecasts 3 s of the 39 channels."""
    monkeypatch.setenv("SKTACTILE_DATA", str(tmp_path))
    (block,) = _python_blocks("index.rst")
    namespace = {"print": lambda *args: None}
    exec(compile(block, "index.rst", "exec"), namespace)
    test = namespace["test"]
    assert namespace["forecast"].shape == (int(test.sum()), 300, 39)
    assert np.isfinite(namespace["forecast"]).all()


def test_getting_started_first_forecast_runs():
    blocks = [b for b in _python_blocks("getting_started.rst") if "make_quasi_periodic" in b]
    assert len(blocks) == 1
    namespace = {"print": lambda *args: None}
    exec(compile(blocks[0], "getting_started.rst", "exec"), namespace)
    w, test, esn = namespace["w"], namespace["test"], namespace["esn"]
    assert namespace["forecast"].shape == (int(test.sum()), 300, 39)
    assert esn.score(w.X[test], w.y[test]) > 0.5


@pytest.mark.parametrize("env, expected", [(None, set()), ("1", {"sklearn", "numpy", "scipy",
                                                               "librosa", "optuna", "mujoco"})])
def test_intersphinx_only_with_network_opt_in(monkeypatch, env, expected):
    """Offline -W builds must not try to download inventories (an unreachable one warns)."""
    if env is None:
        monkeypatch.delenv("SKTACTILE_INTERSPHINX", raising=False)
    else:
        monkeypatch.setenv("SKTACTILE_INTERSPHINX", env)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    namespace = {"__file__": str(DOCS / "conf.py")}
    exec(compile((DOCS / "conf.py").read_text(encoding="utf-8"), "conf.py", "exec"), namespace)
    mapping = namespace["intersphinx_mapping"]
    assert expected <= set(mapping) if expected else mapping == {}


def test_preprocessing_page_states_the_allegro_layout_of_the_code():
    from sktactile.preprocessing import TekscanLayout

    layout = TekscanLayout.allegro()
    page = " ".join((DOCS / "user_guide" / "preprocessing.rst").read_text().split())
    rows, cols = layout.section_shapes[0]
    assert f"palm of {rows} x {cols} taxels" in page
    assert "sheet of {} x {} cells".format(*layout.grid_shape) in page
    assert f"{layout.n_taxels}-taxel" in page


def test_tekscan_recordings_page_runs(tmp_path, monkeypatch, capsys):
    """Every Python block of the recordings page runs as written, one after the other,
    and prints what its comments say."""
    pytest.importorskip("soundfile")
    monkeypatch.chdir(tmp_path)
    blocks = _python_blocks("user_guide/tekscan_recordings.rst")
    assert len(blocks) >= 5
    namespace = {}
    for k, block in enumerate(blocks):
        exec(compile(block, f"tekscan_recordings.rst, block {k}", "exec"), namespace)
        printed = capsys.readouterr().out.split()
        # the comment line right after a print(...) holds what it prints
        lines = block.splitlines()
        expected = [after.strip()[2:] for before, after in zip(lines[:-1], lines[1:], strict=True)
                    if before.startswith("print(") and after.startswith("# ")]
        assert printed == " ".join(expected).split(), (k, printed, expected)
    data = namespace["data"]
    assert data.layout.section_names == ("heel", "midfoot", "forefoot", "toes")
