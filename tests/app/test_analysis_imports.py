"""mbnav.analysis reads result files only: with torch and PyBullet unimportable it still imports
(every submodule) and reads a packed result into a success table and a figure.

Each case runs in a fresh interpreter whose ``sys.meta_path`` starts with a finder that raises
ImportError for ``torch`` and ``pybullet`` (and their submodules), so an import of either,
direct or through another mbnav layer, at import time or inside a function, fails the test.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BLOCKED = ("torch", "pybullet")
#: Layers that import torch or PyBullet (or drive them): analysis must not load any of them.
FORBIDDEN_MODULES = ("mbnav.experiment", "mbnav.cli", "mbnav.sim", "mbnav.nav", "mbnav.models",
                     "mbnav.measure", "mbnav.fitness", "mbnav.env", "hydra")

BLOCKER = textwrap.dedent(f"""
    import sys

    class Blocked:
        def find_spec(self, name, path=None, target=None):
            if name.split(".")[0] in {BLOCKED!r}:
                raise ImportError(f"{{name}} is blocked: mbnav.analysis must not import it")
            return None

    sys.meta_path.insert(0, Blocked())
""")


def _run(body: str) -> dict:
    """Run ``body`` after the blocker in a fresh interpreter; the JSON it prints last."""
    code = BLOCKER + textwrap.dedent(body)
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_the_blocker_blocks():
    out = _run("""
        import json
        failed = []
        # pybullet_data is a different package: not blocked; mbnav.models fails through torch
        for name in ("torch", "pybullet", "pybullet_data", "mbnav.models"):
            try:
                __import__(name)
            except ImportError:
                failed.append(name)
        print(json.dumps(failed))
    """)
    assert out == ["torch", "pybullet", "mbnav.models"]


def test_analysis_and_every_submodule_import_without_torch_and_pybullet():
    out = _run(f"""
        import importlib, json, pkgutil, sys
        import mbnav.analysis as an
        names = sorted(m.name for m in pkgutil.walk_packages(an.__path__, "mbnav.analysis."))
        for name in names:
            importlib.import_module(name)
        loaded = sorted(m for m in sys.modules
                        if any(m == f or m.startswith(f + ".") for f in {FORBIDDEN_MODULES!r}))
        print(json.dumps({{"modules": names, "loaded": loaded}}))
    """)
    assert {"mbnav.analysis.load", "mbnav.analysis.imagestats", "mbnav.analysis.capacity",
            "mbnav.analysis.tables", "mbnav.analysis.pack"} <= set(out["modules"])
    assert out["loaded"] == []


def test_a_packed_result_reads_into_a_table_and_figures_without_torch_and_pybullet():
    """docs/results/paper_fig3: the success table gives the page's LSH 96/100 at 32,000 KCs; the
    figures of Fig. 4A and of the false-familiar rates, the pure image numbers and the pure
    tables run too, and none of it loads a forbidden module."""
    out = _run(f"""
        import json, sys
        import numpy as np
        import pandas as pd
        import mbnav.analysis as an
        from mbnav.analysis import imagestats as S

        df = an.load_results("docs/results/paper_fig3")
        t = an.success_table(df, ["model", "encoder.n_kc"])
        lsh = t[(t["model"] == "LSH") & (t["encoder.n_kc"] == 32000)].iloc[0]
        fig = an.plot_success_vs_nkc(df)
        fig.canvas.draw()
        views = an.route_views("docs/results/paper_fig3").reshape(-1, 33, 22)
        stats = S.view_stats(views[:, :22, :])            # square 22x22 crops
        rates = pd.DataFrame({{"n_kc": [100, 200], "kappa": [0.05, 0.05], "m": [13, 13],
                               **{{c: [0.5, 0.1] for c in an.capacity.SERIES}}}})
        ff = an.plot_false_familiar(rates)
        steps = an.step_time_table(df)
        loaded = sorted(m for m in sys.modules
                        if any(m == f or m.startswith(f + ".") for f in {FORBIDDEN_MODULES!r}))
        print(json.dumps({{"n": int(len(df)), "lsh": [int(lsh["successes"]), int(lsh["n"])],
                           "axes": len(fig.axes), "ff_axes": len(ff.axes),
                           "slope": stats["slope_mean"], "steps": int(steps["trials"].sum()),
                           "loaded": loaded}}))
    """)
    assert out["n"] == 3300 and out["lsh"] == [96, 100]
    assert out["axes"] >= 1 and out["ff_axes"] >= 1 and out["steps"] == 3300
    assert -4 < out["slope"] < 0                     # blurred route views: a falling spectrum
    assert out["loaded"] == []


def test_no_analysis_source_imports_a_forbidden_module_even_inside_a_function():
    """The import-time checks above do not see an import deferred into a function body; the
    source does: every ``import`` / ``from ... import`` of mbnav/analysis/*.py."""
    import ast

    bad = []
    for path in sorted((ROOT / "mbnav" / "analysis").rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module, *(f"{node.module}.{a.name}" for a in node.names)]
            else:
                continue
            for name in names:
                if any(name == f or name.startswith(f + ".")
                       for f in (*BLOCKED, *FORBIDDEN_MODULES)):
                    bad.append(f"{path.relative_to(ROOT)}:{node.lineno}: {name}")
    assert bad == []
