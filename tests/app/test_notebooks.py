"""The three notebooks run top to bottom (nbclient, kernel python3) on a real tiny multirun,
and are committed without outputs."""

from __future__ import annotations

from pathlib import Path

import nbformat
import pytest

NOTEBOOKS = next(p for p in Path(__file__).resolve().parents
                 if (p / "pyproject.toml").is_file()) / "notebooks"
NAMES = ["paper_figures.ipynb", "tables.ipynb", "memory_vs_mbon.ipynb"]


@pytest.mark.parametrize("name", NAMES)
def test_notebook_committed_clean(name):
    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    nbformat.validate(nb)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code, "a notebook without code"
    assert all(c.outputs == [] and c.execution_count is None for c in code)
    assert nb.metadata["kernelspec"]["name"] == "python3"
    # thin: every code cell is short and goes through mbnav.analysis
    assert "from mbnav import analysis as an" in code[0].source
    assert max(len(c.source.splitlines()) for c in code) <= 12


@pytest.mark.parametrize("name", NAMES)
def test_notebook_runs_on_real_results(name, tiny_results, monkeypatch):
    from nbclient import NotebookClient

    monkeypatch.setenv("MBNAV_RESULTS", str(tiny_results))
    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    NotebookClient(nb, kernel_name="python3", timeout=300,
                   resources={"metadata": {"path": str(NOTEBOOKS)}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    tables = [o for o in outputs if "text/html" in o.get("data", {})]
    expected_images = {"paper_figures.ipynb": 4, "tables.ipynb": 0, "memory_vs_mbon.ipynb": 4}
    assert len(images) == expected_images[name]
    assert tables, "no table shown"
    if name != "tables.ipynb":   # the figure notebooks say which folder they read
        assert str(tiny_results) in "".join(o.get("text", "") for o in outputs)
