"""Every notebook in notebooks/ runs headless in quick mode and shows what it promises."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

jupytext = pytest.importorskip("jupytext")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.py"))
KERNEL = "encircle-test-python"


@pytest.fixture
def kernel_name(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> str:
    """A kernel spec that runs this very interpreter, found before any user-level spec,
    so a fresh venv needs no `ipykernel install`."""
    spec = tmp_path / "jupyter" / "kernels" / KERNEL
    spec.mkdir(parents=True)
    (spec / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "encircle tests", "language": "python"}))
    monkeypatch.setenv("JUPYTER_PATH", str(tmp_path / "jupyter"))
    monkeypatch.setenv("ENCIRCLE_NOTEBOOK_QUICK", "1")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    return KERNEL


def _execute(path: Path, kernel_name: str, cwd: Path):
    nb = jupytext.read(path)
    client = nbclient.NotebookClient(nb, kernel_name=kernel_name, timeout=120,
                                     resources={"metadata": {"path": str(cwd)}})
    client.execute()
    return nb


def _outputs(nb) -> tuple[str, int]:
    text, images = [], 0
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            if out.get("output_type") == "stream":
                text.append(out["text"])
            data = out.get("data", {})
            text.append(data.get("text/plain", ""))
            images += "image/png" in data
    return "".join(text), images


def test_there_are_notebooks() -> None:
    assert any(p.name == "tune_gains.py" for p in NOTEBOOKS)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs_in_quick_mode(path: Path, kernel_name: str, tmp_path: Path) -> None:
    nb = _execute(path, kernel_name, tmp_path)
    text, images = _outputs(nb)
    assert not any(o.get("output_type") == "error"
                   for c in nb.cells for o in c.get("outputs", []))
    assert images >= 1, "no figure shown"
    if path.stem == "tune_gains":
        # Quick mode: 60 s with the defaults, one steady-state window of the 3 robots.
        assert "n=3" in text
        assert "| window | n | quantity |" in text
        assert "distance to target [m]" in text and "angular speed [rad/s]" in text
        assert images >= 2, "trajectories and Fig. 5 expected"
        assert "60 s" in text, "quick mode did not shorten the run"
