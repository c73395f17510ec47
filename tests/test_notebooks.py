"""Every notebook in notebooks/ runs headless in quick mode and shows what it promises."""

from __future__ import annotations

from pathlib import Path

import jupytext
import pytest

FOLDER = Path(__file__).resolve().parents[1] / "notebooks"
NOTEBOOKS = sorted(FOLDER.glob("*.py"))

#: The notebook suite. The test below fails when a file is added or
#: removed without this set changing with it.
EXPECTED = {"00-tour", "01-derivations", "02-spectra", "03-certificates", "04-validation",
            "05-tune-gains", "06-gain-design"}
#: Notebooks written against a package that is not in this tree yet: 06 needs
#: ``analysis/design`` (the casadi gain design, another branch). The lead removes the entry
#: when merging; ``test_awaited_packages_are_still_missing`` fails as soon as the package
#: is in the tree, so the entry cannot outlive its reason. (The tree is checked, not the
#: import: an editable install elsewhere may make the module importable.)
AWAITING: dict[str, str] = {}

#: What each notebook must print (text/plain, text/html or stream output), beyond a figure.
MUST_SHOW = {
    "00-tour": ["refuted", "conditional", "kinematics-polar", "<table"],
    "01-derivations": ["text/latex", "sin", "agree"],
    "02-spectra": ["Version 1", "Version 2", "Version 3", "order kept"],
    "03-certificates": ["reduced", "all-n", "full", "<table"],
    "04-validation": ["laser", "predicted", "measured", "L2 gain", "<table"],
    "05-tune-gains": ["quick mode: 60 s and 80 s runs", "angular speed [rad/s]",
                      "peak wheel speed", "L2 gain", "<table"],
    "06-gain-design": ["IPOPT", "settle time (2% band)", "hand-picked", "designed sooner",
                       "<table"],
}


def _outputs(nb) -> tuple[str, int]:
    text, images = [], 0
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            if out.get("output_type") == "stream":
                text.append(out["text"])
            data = out.get("data", {})
            for mime in ("text/plain", "text/html", "text/latex", "text/markdown"):
                if mime in data:
                    text.append(f"[{mime}]" + data[mime])
            images += ("image/png" in data) + data.get("text/html", "").count(
                "data:image/png;base64,")
    return "".join(text), images


def test_the_suite_is_the_expected_set_of_notebooks() -> None:
    assert {p.stem for p in NOTEBOOKS} == EXPECTED
    assert set(AWAITING) <= EXPECTED and set(MUST_SHOW) == EXPECTED


def test_awaited_packages_are_still_missing() -> None:
    for stem, path in AWAITING.items():
        assert not (FOLDER.parent / path).exists(), (
            f"{path} exists now: remove {stem!r} from AWAITING so that it is executed")


def test_notebooks_are_jupytext_percent_paired_with_ipynb() -> None:
    for path in NOTEBOOKS:
        meta = jupytext.read(path).metadata["jupytext"]
        assert meta["formats"] == "ipynb,py:percent", path.name


@pytest.mark.parametrize("stem", sorted(EXPECTED - set(AWAITING)))
def test_notebook_runs_in_quick_mode(stem: str, quick_report) -> None:
    """As the quick report executed it (tests/conftest.py: headless, its own kernel of
    this interpreter, ``ENCIRCLE_NOTEBOOK_QUICK=1``), its widgets not yet flattened."""
    nb = quick_report.notebooks[stem]
    errors = [o for c in nb.cells for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors
    text, images = _outputs(nb)
    assert images >= 1, "no figure shown"
    for needle in MUST_SHOW[stem]:
        assert needle in text, f"{stem} does not show {needle!r}"
    assert "Traceback" not in text
