"""The three notebooks run top to bottom (nbclient, kernel python3) on the results that ship in
docs/results (the default: what a fresh clone opens) and, in the slow run, on a real tiny multirun
given through their environment variables; they are committed without outputs."""

from __future__ import annotations

from pathlib import Path

import nbformat
import pytest

ROOT = next(p for p in Path(__file__).resolve().parents if (p / "pyproject.toml").is_file())
NOTEBOOKS = ROOT / "notebooks"
NAMES = ["paper_figures.ipynb", "tables.ipynb", "memory_vs_mbon.ipynb"]
EXPECTED_IMAGES = {"paper_figures.ipynb": 4, "tables.ipynb": 0, "memory_vs_mbon.ipynb": 4}
# the shipped packs each notebook section opens on (first section first)
SHIPPED = {"paper_figures.ipynb": ["paper_fig3"], "tables.ipynb": ["paper_fig3"],
           "memory_vs_mbon.ipynb": ["memory_vs_mbon", "readouts"]}
ENV = ("MBNAV_RESULTS", "MBNAV_READOUTS")


def unpacked(folder: str) -> str:
    return (f"docs/results/{folder} holds no packed results: make them with python -m "
            f"mbnav.analysis.pack outputs/multirun/{folder} docs/results/{folder}")


def execute(name: str) -> tuple[list, str]:
    from nbclient import NotebookClient

    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    NotebookClient(nb, kernel_name="python3", timeout=300,
                   resources={"metadata": {"path": str(NOTEBOOKS)}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    errors = [f"{o.ename}: {o.evalue}" for o in outputs if o.output_type == "error"]
    assert not errors, errors
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) == EXPECTED_IMAGES[name]
    assert [o for o in outputs if "text/html" in o.get("data", {})], "no table shown"
    return outputs, "".join(o.get("text", "") for o in outputs)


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
    # each section names its own folder and variable; the markdown says how the data was made
    text = "\n".join(c.source for c in nb.cells)
    for folder in SHIPPED[name]:
        assert f'an.results_path("docs/results/{folder}"' in text
        assert (ROOT / "docs" / "results" / folder / "README.md").is_file(), unpacked(folder)
    assert "python -m mbnav.run -m experiment=" in text


@pytest.mark.parametrize("name", NAMES)
def test_notebook_opens_on_shipped_results(name, monkeypatch):
    """A fresh clone: the notebooks read docs/results/* and say so. memory_vs_mbon runs with
    $MBNAV_RESULTS set (to the folder its first section opens on anyway): its readout section
    still reads its own folder, docs/results/readouts, and its table counts those trials."""
    from mbnav import analysis as an

    for var in ENV:
        monkeypatch.delenv(var, raising=False)
    folders = [ROOT / "docs" / "results" / f for f in SHIPPED[name]]
    for folder in folders:
        assert an.is_packed(folder), unpacked(folder.name)
        assert an.results_path(f"docs/results/{folder.name}") == folder
    if name == "memory_vs_mbon.ipynb":
        monkeypatch.setenv("MBNAV_RESULTS", str(folders[0]))
    outputs, printed = execute(name)
    for folder in folders:
        assert f"trials in {folder}\n" in printed or f"runs in {folder}\n" in printed, printed
    if name == "memory_vs_mbon.ipynb":
        assert f"{len(an.load_results(folders[1]))} trials in {folders[1]}\n" in printed
        table = next(o["data"]["text/html"] for o in outputs if "text/html" in o.get("data", {})
                     and "silenced_fraction" in o["data"]["text/html"])
        assert "LSH" not in table and "MBON" in table


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_notebook_runs_on_a_sweep_folder(name, tiny_results, monkeypatch):
    for var in ENV:
        monkeypatch.setenv(var, str(tiny_results))
    _, printed = execute(name)
    if name != "tables.ipynb":   # the figure notebooks say which folder they read
        assert str(tiny_results) in printed
