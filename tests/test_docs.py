"""The documentation site builds with warnings as errors, and what it shows is true.

* ``mkdocs build --strict`` into a temporary directory (broken links, missing pages, pages left
  out of the nav, unresolved API cross-references and docstring problems are errors);
* the tutorial's code blocks run in order and write the figures the tutorial shows;
* the design file example in ``docs/design-files.md`` loads;
* the CLI reference lists every subcommand.

Skipped (with the reason) only when the doc tool is not installed: ``pip install -e ".[docs]"``.
"""

from __future__ import annotations

import importlib.util
import os
import pathlib
import re
import subprocess
import sys
import time

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"

def _missing_doc_tools() -> str | None:
    for module in ("mkdocs", "mkdocstrings", "mkdocstrings_handlers"):
        if importlib.util.find_spec(module) is None:
            return (f"the doc tool is not installed ({module} missing): "
                    'pip install -e ".[docs]"')
    return None


needs_docs = pytest.mark.skipif(_missing_doc_tools() is not None,
                                reason=_missing_doc_tools() or "")


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("site")
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--clean",
                           "-f", str(ROOT / "mkdocs.yml"), "-d", str(out)],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    return out, proc, time.perf_counter() - start


@needs_docs
def test_site_builds_with_warnings_as_errors(site):
    out, proc, wall = site
    log = proc.stdout + proc.stderr
    assert proc.returncode == 0, log
    assert "WARNING" not in log, log
    assert wall < 90.0, f"docs build took {wall:.0f} s"
    for page in ("index", "install/index", "tutorial/index", "model/index", "solver/index",
                 "design-files/index", "cli/index", "gui/index", "hardware/index",
                 "workspace/index", "trajectories/index", "reproduce/index",
                 "api/pcmkit/index", "api/analysis/index", "api/design/index"):
        assert (out / f"{page}.html").stat().st_size > 2_000, page
    for image in ("tutorial/ellipsoids.png", "tutorial/plane.png", "gui.png"):
        assert (out / image).is_file(), image


@needs_docs
def test_api_reference_is_generated_from_the_docstrings(site):
    out, proc, _ = site
    assert proc.returncode == 0
    api = (out / "api" / "pcmkit" / "index.html").read_text()
    for anchor in ("pcmkit.load_design", "pcmkit.robot.Robot.forward",
                   "pcmkit.robot.Robot.inverse", "pcmkit.solution.Solution"):
        assert f'id="{anchor}"' in api, anchor
    analysis = (out / "api" / "analysis" / "index.html").read_text()
    for anchor in ("pcmkit.analysis.workspace.workspace_map",
                   "pcmkit.analysis.jacobian.sensitivities",
                   "pcmkit.analysis.trajectory.solve_trajectory"):
        assert f'id="{anchor}"' in analysis, anchor
    assert "Translational and rotational ellipsoids for unit input norm" in analysis
    for page in (out / "api").glob("*/index.html"):       # Sphinx roles rendered as code
        assert not re.search(r":(func|class|meth|attr|data|mod):[`<]", page.read_text()), page


@needs_docs
def test_cli_reference_lists_every_subcommand(site):
    out, proc, _ = site
    assert proc.returncode == 0
    from pcmkit.cli import build_parser

    text = (out / "cli" / "index.html").read_text()
    parser = build_parser()
    sub = next(a for a in parser._actions if hasattr(a, "choices") and a.choices)
    for name in [*sub.choices, "reproduce"]:
        assert f"pcmkit {name}" in text, name


def _python_blocks(page: pathlib.Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", page.read_text(), re.S)


def test_tutorial_runs_and_writes_its_figures(tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    pytest.importorskip("xarray")
    blocks = _python_blocks(DOCS / "tutorial.md")
    assert len(blocks) >= 6
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile("\n".join(blocks), str(DOCS / "tutorial.md"), "exec"), namespace)
    assert namespace["sol"].converged and namespace["ik"].converged
    assert namespace["row"]["points"] > 10
    shown = re.findall(r"\]\(tutorial/([^)]+\.png)\)", (DOCS / "tutorial.md").read_text())
    assert sorted(shown) == ["ellipsoids.png", "plane.png"]
    for name in shown:
        assert (tmp_path / name).stat().st_size > 10_000, name
        assert (DOCS / "tutorial" / name).is_file(), name


def test_tutorial_outputs_match_what_the_page_shows(tmp_path, monkeypatch, capsys):
    pytest.importorskip("xarray")
    text = (DOCS / "tutorial.md").read_text()
    code = re.findall(r"```python\n(.*?)```", text, re.S)[:5]   # up to the workspace plane
    shown = re.findall(r"```text\n(.*?)```", text, re.S)[:5]
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for block, expected in zip(code, shown, strict=True):
        exec(compile(block, "tutorial.md", "exec"), namespace)
        assert capsys.readouterr().out == expected


def test_design_file_example_loads(tmp_path):
    import pcmkit

    blocks = re.findall(r"```toml\n(.*?)```", (DOCS / "design-files.md").read_text(), re.S)
    assert blocks
    for k, block in enumerate(blocks):
        path = tmp_path / f"example{k}.toml"
        path.write_text(block)
        robot = pcmkit.load_design(path)
        assert robot.home_solution().converged


def test_every_design_field_is_documented():
    from pcmkit.design import io

    text = (DOCS / "design-files.md").read_text()
    models = [io._DesignFile, io._ModelFile, io._MaterialFile, io._SectionFile,
              io._LinearGuideFile, io._RotaryArmFile, io._RodFeedFile, io._RodFile,
              io._DeltaFile, io._BodyFile]
    missing = [f"{m.__name__}.{name}" for m in models for name in m.model_fields
               if f"`{name}`" not in text and f"[{name}" not in text]
    assert not missing, f"fields not in docs/design-files.md: {missing}"


# "docs/model.md section 2.3", "docs/model.md sections 2.3 and 3", across a comment's line break
_NUMBER = r"\d+(?:\.\d+)*"
_CITATION = re.compile(rf"docs/model\.md[\s#]+sections?[\s#]+({_NUMBER}(?:(?:[\s#]*,[\s#]*|"
                       rf"[\s#]+and[\s#]+){_NUMBER})*)")
# this file names the form it rejects
_BARE_MODEL_MD_ALLOWED = {"tests/test_docs.py"}


def _model_sections() -> set[str]:
    headings = re.findall(rf"^#{{2,4}} ({_NUMBER})\.? ", (DOCS / "model.md").read_text(), re.M)
    return set(headings)


def _cited_sections(text: str) -> list[str]:
    return [n for group in _CITATION.findall(text) for n in re.findall(_NUMBER, group)]


def _citing_files() -> list[pathlib.Path]:
    files = [ROOT / "README.md", *DOCS.rglob("*.md")]
    for folder in ("src", "tests", "benchmarks"):
        files += [p for p in (ROOT / folder).rglob("*") if p.suffix in (".py", ".toml", ".md")]
    return files


def test_citation_parser_reads_every_form():
    assert _cited_sections("(docs/model.md sections\n# 2.3 and 3;") == ["2.3", "3"]
    assert _cited_sections("docs/model.md section 2.1, docs/model.md sections 1, 4") == [
        "2.1", "1", "4"]
    assert "9.9" not in _model_sections()


def test_every_model_citation_names_a_section_of_docs_model_md():
    sections = _model_sections()
    assert {"1", "2", "2.1", "2.3", "3"} <= sections
    cited: dict[str, list[str]] = {}
    for path in _citing_files():
        for number in _cited_sections(path.read_text()):
            cited.setdefault(number, []).append(str(path.relative_to(ROOT)))
    assert "2.3" in cited and "3" in cited        # the built-in designs cite these
    missing = {n: files for n, files in cited.items() if n not in sections}
    assert not missing, f"citations of sections that docs/model.md does not have: {missing}"


def test_model_notes_are_cited_in_the_repository_not_outside_it():
    bare = [str(path.relative_to(ROOT)) for path in _citing_files()
            if "MODEL.md" in path.read_text()
            and str(path.relative_to(ROOT)) not in _BARE_MODEL_MD_ALLOWED]
    assert not bare, f"cite docs/model.md (with a section), not MODEL.md: {bare}"
