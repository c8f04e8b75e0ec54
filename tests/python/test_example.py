"""docs/examples/notebook_cells_defects.py runs on its synthetic label movie
and writes its figures (the example must keep working with the module)."""
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(HERE, "..", "..", "docs", "examples", "notebook_cells_defects.py")


def test_example_writes_its_figures(tmp_path):
    r = subprocess.run([sys.executable, SCRIPT, "--out", str(tmp_path)], capture_output=True, text=True,
                       env={**os.environ, "MPLBACKEND": "Agg"})
    assert r.returncode == 0, r.stderr
    assert "480 cells" in r.stdout  # 80 cells in each of 6 frames
    for name in ("cells.png", "msd.png", "defects.png"):
        assert os.path.getsize(tmp_path / name) > 10000, name
