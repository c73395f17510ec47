"""The README's picture: the trajectories of ``paper-fig4`` (the paper's Fig. 4), simulated
with ideal localization over the scenario's whole duration and drawn small.

``python -m analysis.report.readme_figure docs/paper-fig4-trajectories.png`` (what
``make readme-figure`` runs). Choices: ideal localization (deterministic, seed 0, and a
few seconds), 80 dpi (a 512 x 480 px PNG).
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

DPI = 80


def readme_figure(path: str | Path, scenario: str = "paper-fig4") -> Path:
    """Simulate ``scenario`` (ideal localization, seed 0) and write its trajectories."""
    from analysis.plots import plot_trajectories
    from encircle_core.sim.runfile import read_run, save_run
    from encircle_core.sim.scenario import load_scenario
    from encircle_core.sim.simulate import simulate

    run = simulate(load_scenario(scenario), localization="ideal", seed=0)
    with tempfile.TemporaryDirectory() as tmp:
        save_run(run, Path(tmp))
        arrays, info = read_run(Path(tmp))
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        return plot_trajectories(arrays, info, path, dpi=DPI)


def main(argv: list[str] | None = None) -> int:
    """Command line: one argument, the PNG to write."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1 or not args[0].endswith(".png"):
        print("usage: python -m analysis.report.readme_figure OUT.png", file=sys.stderr)
        return 2
    print(f"wrote {readme_figure(args[0])}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
