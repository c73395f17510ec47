"""The tuning notebook's figure, redrawn in place on every slider step.

Choices (docs/architecture.md, "Live tuning"): one matplotlib figure made once and kept,
whose line data are replaced on each update (axes, ticks and fonts are not rebuilt, which
is most of matplotlib's time on a fresh figure); no tight bounding box and no layout
engine (each costs a second draw); at most :data:`POINTS` samples per line (the panels are
a few hundred pixels wide); PNG at zlib level 1. Six panels: the trajectories, the
Fig. 5 quantities (distance to the target, consecutive distance, angular speed) with
their expected values, the wheel speeds against the limit, and the eigenvalues of the
error dynamics with the Euler stability disc at ``dt``.
"""

from __future__ import annotations

import io
import threading
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from analysis.tuning import TuneResult, wheel_speeds
from encircle_core.sim.metrics import formation_series

__all__ = ["POINTS", "LiveFigure"]

#: The most samples drawn per line.
POINTS = 600

_LABELS = (("trajectories", "x [m]", "y [m]"),
           ("distance to target", "t [s]", "rho [m]"),
           ("consecutive distance", "t [s]", "[m]"),
           ("angular speed", "t [s]", "[rad/s]"),
           ("wheel speed", "t [s]", "[m/s]"),
           ("eigenvalues of the error dynamics", "Re [1/s]", "Im [1/s]"))


class LiveFigure:
    """A kept figure; :meth:`png` draws a :class:`~analysis.tuning.TuneResult` into it.

    Thread-safe: the notebook draws from slider callbacks and from the laser listener.
    """

    def __init__(self, width: float = 12.0, height: float = 6.6, dpi: int = 72) -> None:
        self._lock = threading.Lock()
        self.fig = Figure(figsize=(width, height), dpi=dpi)
        FigureCanvasAgg(self.fig)
        self.axes = self.fig.subplots(2, 3)
        self.fig.subplots_adjust(left=0.05, right=0.985, bottom=0.08, top=0.89,
                                 wspace=0.28, hspace=0.42)
        for ax, (title, xlabel, ylabel) in zip(self.axes.flat, _LABELS, strict=True):
            ax.set_xlabel(xlabel, fontsize=8, labelpad=1)
            ax.set_ylabel(ylabel, fontsize=8, labelpad=1)
            ax.set_title(title, fontsize=9)
            ax.tick_params(labelsize=7, pad=1)
            ax.xaxis.set_major_locator(MaxNLocator(4))
            ax.yaxis.set_major_locator(MaxNLocator(4))
            ax.grid(alpha=0.3)
        self._lines: list[list[Any]] = []
        kw = {"color": "k", "ls": "--", "lw": 0.8}
        self._refs = [ax.plot([], [], **kw)[0] for ax in self.axes.flat[:5]]
        ex = self.axes.flat[5]
        self._disc = ex.plot([], [], color="C2", lw=1.0)[0]
        self._eig = ex.scatter([], [], s=12, c="C0", zorder=3)
        self._target = self.axes.flat[0].plot([], [], "k+", ms=8)[0]
        self.axes.flat[0].set_aspect("equal", adjustable="datalim")

    def _robots(self, n: int) -> None:
        if len(self._lines) == n:
            return
        for per in self._lines:
            for line in per:
                line.remove()
        self._lines = [[ax.plot([], [], lw=0.8, color=f"C{i % 10}")[0]
                        for ax in self.axes.flat[:5]] for i in range(n)]

    def png(self, res: TuneResult, title: str) -> bytes:
        """The figure of ``res`` as PNG bytes, headed ``title``."""
        a = res.run.arrays
        t, pose = a["t"], a["pose"]
        series = formation_series(t, pose, a["active"], a["target"])
        wheels = wheel_speeds(res.run)
        k = slice(None, None, max(1, -(-len(t) // POINTS)))
        windows = res.run.metrics["windows"]
        last = windows[-1] if windows else None
        R = res.run.scenario.planner.R
        with self._lock:
            self._robots(pose.shape[1])
            for i, per in enumerate(self._lines):
                ys = (pose[k, i, 1], series["rho"][k, i], series["gap_dist"][k, i],
                      series["phase_rate"][k, i], wheels[k, i])
                per[0].set_data(pose[k, i, 0], ys[0])
                for line, y in zip(per[1:], ys[1:], strict=True):
                    line.set_data(t[k], y)
            circle = np.linspace(0.0, 2.0 * np.pi, 121)
            tx, ty = a["target"][-1]
            self._target.set_data([tx], [ty])
            self._refs[0].set_data(tx + R * np.cos(circle), ty + R * np.sin(circle))
            last = last or {}
            expected = (R, last.get("consecutive_distance_expected"),
                        last.get("angular_speed_expected"), res.wheel_limit)
            for line, value in zip(self._refs[1:], expected, strict=True):
                line.set_data(*(([t[0], t[-1]], [value, value]) if value is not None
                                else ([], [])))
            for ax in self.axes.flat[:5]:
                ax.relim()
                ax.autoscale_view()
            self._spectrum(res)
            self.fig.suptitle(title, fontsize=10)
            buf = io.BytesIO()
            self.fig.savefig(buf, format="png", pil_kwargs={"compress_level": 1})
        return buf.getvalue()

    def _spectrum(self, res: TuneResult) -> None:
        ax = self.axes.flat[5]
        spec = res.spectrum
        if spec is None:
            self._eig.set_offsets(np.empty((0, 2)))
            self._disc.set_data([], [])
            ax.set_title("eigenvalues: no ring (fewer than 2 robots)", fontsize=9)
            return
        self._eig.set_offsets(np.c_[spec.eig.real, spec.eig.imag])
        r = 1.0 / spec.dt
        span = max(float(np.max(np.abs(spec.eig))), 1e-9) * 1.3
        # the Euler disc |1 + dt lambda| < 1, its part near the eigenvalues
        ang = np.linspace(-np.pi, np.pi, 721)
        x, y = -r + r * np.cos(ang), r * np.sin(ang)
        near = (np.abs(x) <= span) & (np.abs(y) <= span)
        self._disc.set_data(np.where(near, x, np.nan), np.where(near, y, np.nan))
        state = "stable" if spec.sampled_stable else "UNSTABLE"
        order = "order kept" if spec.order_kept else "order NOT kept"
        ax.set_xlim(-span, 0.25 * span)
        ax.set_ylim(-0.7 * span, 0.7 * span)
        ax.set_title(f"eigenvalues, n = {spec.n}: {state} at dt = {spec.dt:g} s, {order}",
                     fontsize=8)
