"""The documentation agrees with the code: every public name in the API reference, every
referenced label defined, every example folder and page in place, and every Python block
of README.md and of the docs' pages runs.

These tests read and run the files without Sphinx: the build itself is
``SKTACTILE_QUICK=1 sphinx-build -W -b html docs docs/_build/html``.
"""

import ast
import importlib
import re
import textwrap
from dataclasses import dataclass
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


# ------------------------------------------------------------------------------ code blocks
# Every Python block of README.md and of the docs' pages runs (STYLE.md: every code block a
# user reads is run by the tests). The blocks of a page run in order in one namespace,
# seeded with small data for the names its fragments take from the prose around them
# (``primers``, ``futures``, ``trials``, ...): data and the robot's stand-ins only, never
# a library name, which the blocks import themselves. A block that cannot run here is
# marked in its page by a comment right above it, ``.. skip-test: reason`` (rst) or
# ``<!-- skip-test: reason -->`` (markdown); SKIPPED repeats the reasons, so that every
# skip shows in this file and none is silent. A skipped block is still compiled.

_SKIP_RST = re.compile(r"^\s*\.\. skip-test:\s*(.*?)\s*$")
_SKIP_MD = re.compile(r"^\s*<!-- skip-test:\s*(.*?)\s*-->\s*$")

SKIPPED = {
    "user_guide/esn.rst": [
        "a PSO search: 200 cross-validated fits of a 100-unit ESN (tens of minutes)",
    ],
    "user_guide/model_selection.rst": [
        "a PSO search: 300 cross-validated fits of a 200-unit ESN (tens of minutes)",
    ],
    "user_guide/realtime.rst": [
        "the robot's loop: running, read_frame, predicted_slip and close_hand are the robot's",
        "needs ROS 2 (rclpy and a message package), which PyPI does not provide",
    ],
}

# pages whose blocks need a package that the test extra does not install
_NEEDS = {"user_guide/data_conventions.rst": "sktime",
          "user_guide/sktime.rst": "sktime",
          "user_guide/tekscan_recordings.rst": "soundfile"}

# pages whose comment line right after a ``print(...)`` holds what it prints
_PRINTS_CHECKED = {"user_guide/tekscan_recordings.rst"}


@dataclass
class _Block:
    code: str
    line: int  # first line of the code in its file (1-based)
    skip: str | None


def _indent(line):
    return len(line) - len(line.lstrip())


def _code_blocks(path):
    """The Python blocks of an rst or markdown file, each with its skip reason (or None)."""
    lines = path.read_text(encoding="utf-8").splitlines()
    markdown = path.suffix == ".md"
    marker_re = _SKIP_MD if markdown else _SKIP_RST
    blocks, skip, marker_line, i = [], None, None, 0
    while i < len(lines):
        line = lines[i]
        marker = marker_re.match(line)
        opening = (re.match(r"^```python\s*$", line) if markdown
                   else re.match(r"^(\s*)\.\. code-block::\s*python\s*$", line))
        if marker:
            assert skip is None and marker.group(1), f"{path.name}:{i + 1}: a bad skip-test marker"
            skip, marker_line = marker.group(1), i + 1
        elif opening:
            start = i + 1
            if markdown:
                end = next(j for j in range(start, len(lines)) if lines[j].startswith("```"))
                body, i = lines[start:end], end
            else:
                end = start
                while end < len(lines) and (not lines[end].strip()
                                            or _indent(lines[end]) > len(opening.group(1))):
                    end += 1
                body, i = lines[start:end], end - 1
                while body and (not body[0].strip() or body[0].strip().startswith(":")):
                    body, start = body[1:], start + 1  # the directive's options
            blocks.append(_Block(textwrap.dedent("\n".join(body)).strip("\n") + "\n", start + 1,
                                 skip))
            skip = None
        elif line.strip() and skip is not None:
            raise AssertionError(f"{path.name}:{marker_line}: a skip-test marker must stand "
                                 "right above a Python block")
        i += 1
    assert skip is None, f"{path.name}:{marker_line}: a skip-test marker after the last block"
    return blocks


def _page_name(path):
    return path.name if path.parent == ROOT else path.relative_to(DOCS).as_posix()


def _code_pages():
    pages = [ROOT / "README.md"] + sorted(_rst_files())
    return [_page_name(p) for p in pages if _code_blocks(p)]


def _page_path(page):
    return ROOT / page if page == "README.md" else DOCS / page


def _simulates(page):
    return any(re.search(r"\b(fetch|make)_bottle_rotation\(", b.code)
               for b in _code_blocks(_page_path(page)) if b.skip is None)


# -- the names a page's fragments take from its prose: small real data, a few seconds a page
def _quasi_periodic(n_trials, n_frames, n_channels=39):
    from sktactile.datasets import make_quasi_periodic

    return make_quasi_periodic(n_trials, n_frames, n_channels, period=1.0, random_state=0)


def _forecast_windows(n_trials=2, per_trial=1, n_channels=39):
    """Primers (n, 150, C), futures (n, 300, C) and the trial of each window."""
    from sktactile.preprocessing import make_windows

    w = make_windows(_quasi_periodic(n_trials, 450 + 20 * (per_trial - 1), n_channels),
                     n_primer=150, horizon=300, stride=20)
    return w.X, w.y, w.trial


def _esn_page():
    primers, futures, trial = _forecast_windows()
    angle = np.sin(np.linspace(0, 2 * np.pi, 450))[None].repeat(len(primers), axis=0)
    X = np.concatenate([primers, angle[:, :150, None]], axis=2)  # 39 channels + the angle
    return {"primers": primers, "futures": futures, "trial": trial, "X": X,
            "n": len(primers), "planned_angle": angle[:, 150:]}


def _fusion_page():
    from sklearn.utils import Bunch

    rng = np.random.default_rng(0)
    return {"channels": _quasi_periodic(2, 600),
            "data": Bunch(audio=rng.standard_normal((2, 600 * 160)).astype(np.float32),
                          audio_rate=16000)}


def _realtime_page():
    from sktactile.esn import ESNRegressor

    primers, futures, _ = _forecast_windows(n_channels=3)
    return {"esn": ESNRegressor(20, horizon=300, random_state=0).fit(primers, futures)}


def _sequence_page():
    rng = np.random.default_rng(0)
    return {"taxel_windows": rng.integers(0, 256, (6, 300, 1050)).astype(np.uint8),
            "contents": np.array(["water", "rice"] * 3),
            "audio_clips": rng.standard_normal((6, 48000)).astype(np.float32)}


_SEEDS = {
    "user_guide/data_conventions.rst": lambda: {"trials": _quasi_periodic(2, 500, 3)},
    "user_guide/esn.rst": _esn_page,
    "user_guide/fusion.rst": _fusion_page,
    "user_guide/model_selection.rst": dict,
    "user_guide/preprocessing.rst": lambda: {
        "counts": np.random.default_rng(0).integers(0, 256, (2, 5, 1050)).astype(np.uint8),
        "trials": _quasi_periodic(4, 500, 3)},
    "user_guide/realtime.rst": _realtime_page,
    "user_guide/sequence_estimators.rst": _sequence_page,
}


# -- what a page's blocks must give, beyond running
def _check_forecast(ns):
    test = ns["test"]
    assert ns["forecast"].shape == (int(np.sum(test)), 300, 39)
    assert np.isfinite(ns["forecast"]).all()
    if "now" in ns:  # the README's stream of raw frames ends where predict starts
        np.testing.assert_allclose(ns["now"], ns["forecast"][0], rtol=1e-9, atol=1e-9)


def _check_getting_started(ns):
    _check_forecast(ns)
    w, test = ns["w"], ns["test"]
    assert ns["esn"].score(w.X[test], w.y[test]) > 0.5


def _check_recordings(ns):
    assert ns["data"].layout.section_names == ("heel", "midfoot", "forefoot", "toes")


_CHECKS = {
    "README.md": _check_forecast,
    "index.rst": _check_forecast,
    "getting_started.rst": _check_getting_started,
    "user_guide/tekscan_recordings.rst": _check_recordings,
}


def _run_page(page, capsys):
    """Run every block of ``page`` that is not marked skip-test, in order, in one namespace."""
    if page in _NEEDS:
        pytest.importorskip(_NEEDS[page])
    blocks = _code_blocks(_page_path(page))
    assert [b.skip for b in blocks if b.skip] == SKIPPED.get(page, []), (
        f"the skip-test markers of {page} are not those listed in SKIPPED")
    namespace = {"__name__": "__docs__", **_SEEDS.get(page, dict)()}
    for k, block in enumerate(blocks):
        code = compile(block.code, f"{page}, block {k} (line {block.line})", "exec")
        if block.skip:
            continue
        capsys.readouterr()
        exec(code, namespace)
        if page in _PRINTS_CHECKED:
            printed = capsys.readouterr().out.split()
            lines = block.code.splitlines()
            expected = [after.strip()[2:] for before, after in zip(lines[:-1], lines[1:],
                                                                   strict=True)
                        if before.startswith("print(") and after.startswith("# ")]
            assert printed == " ".join(expected).split(), (page, k, printed, expected)
    _CHECKS.get(page, lambda ns: None)(namespace)
    return namespace


def test_code_blocks_are_found(tmp_path):
    """The parser finds the blocks (nested ones and their options included) and the skip
    markers, and refuses a marker that stands above no block."""
    page = tmp_path / "page.rst"
    page.write_text("Text::\n\n   not python\n\n.. skip-test: a robot\n\n.. code-block:: python\n"
                    "\n   loop()\n\n* item\n\n  .. code-block:: python\n     :caption: c\n\n"
                    "     x = 1\n\n       # indented\n\nafter\n", encoding="utf-8")
    assert [(b.code, b.line, b.skip) for b in _code_blocks(page)] == [
        ("loop()\n", 9, "a robot"), ("x = 1\n\n  # indented\n", 16, None)]
    readme = tmp_path / "README.md"
    readme.write_text("```\npip install\n```\n<!-- skip-test: why -->\n```python\nx = 1\n```\n",
                      encoding="utf-8")
    assert [(b.code, b.skip) for b in _code_blocks(readme)] == [("x = 1\n", "why")]
    page.write_text(".. skip-test: lost\n\nA paragraph.\n", encoding="utf-8")
    with pytest.raises(AssertionError, match="must stand right above a Python block"):
        _code_blocks(page)
    pages = _code_pages()
    assert {"README.md", "index.rst", "getting_started.rst", "user_guide/esn.rst"} <= set(pages)
    assert set(SKIPPED) <= set(pages) and set(_SEEDS) <= set(pages)


@pytest.mark.parametrize("page", _code_pages())
def test_code_blocks_run(page, tmp_path, monkeypatch, capsys, request):
    """Every Python block of the page runs as written (on stand-in trials where it fetches
    the simulated dataset: the slow test below runs those on the simulation)."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("SKTACTILE_DATA", str(tmp_path / "data"))
    if _simulates(page):
        request.getfixturevalue("stand_in_simulator")
    _run_page(page, capsys)


@pytest.fixture(scope="module")
def simulated_data_home(tmp_path_factory):
    return tmp_path_factory.mktemp("data")


@pytest.mark.slow  # fetch_bottle_rotation simulates the scene
@pytest.mark.parametrize("page", [p for p in _code_pages() if _simulates(p)])
def test_code_blocks_run_on_the_simulation(page, tmp_path, monkeypatch, capsys,
                                           simulated_data_home):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("SKTACTILE_DATA", str(simulated_data_home))
    _run_page(page, capsys)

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
