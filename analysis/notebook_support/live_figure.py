"""The tuning notebook's figure, redrawn in place on every slider step.

Choices (docs/architecture.md, "Live tuning"): one matplotlib figure made once and kept.
Its data artists are *animated*: the frame (axes, ticks, labels, titles: most of
matplotlib's time) is drawn once and kept as a bitmap, and an update only restores it and
draws the curves on top (blitting). Axis ends are rounded away from zero to a coarse
series (:data:`SERIES`), so that a slider step seldom moves them, and the frame is redrawn
only when a limit or a title changes. At most :data:`POINTS` samples per curve (the
panels are a few hundred pixels wide); PNG at zlib level 1. Six panels: the
trajectories, the Fig. 5 quantities (distance to the target, consecutive distance,
angular speed) with their expected values, the wheel speeds against the limit, and the
eigenvalues of the error dynamics with the Euler stability disc at ``dt``.
"""

from __future__ import annotations

import io
import threading
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator
from PIL import Image

from analysis.tuning import TuneResult, wheel_speeds
from encircle_core.sim.metrics import formation_series

__all__ = ["POINTS", "SERIES", "LiveFigure", "axis_limits", "rounded_up"]

#: The most samples drawn per curve.
POINTS = 600
TICKS = 4  # at most so many tick intervals per axis

_LABELS = (("trajectories (in units of R)", "x / R", "y / R"),
           ("distance to target", "t [s]", "rho / R"),
           ("consecutive distance", "t [s]", "distance / R"),
           ("angular speed", "t [s]", "[rad/s]"),
           ("wheel speed", "t [s]", "[m/s]"),
           ("eigenvalues of the error dynamics", "Re [1/s]", "Im [1/s]"))


#: Axis ends are these times a power of ten (a coarse series, so that a slider step
#: seldom moves them).
SERIES = (1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0)


def rounded_up(x: float) -> float:
    """The smallest value of :data:`SERIES` times a power of ten that is ``>= x > 0``."""
    if not (np.isfinite(x) and x > 0):
        return 1.0
    decade = 10.0 ** np.floor(np.log10(x))
    return float(next(m * decade for m in SERIES if m * decade >= x * (1 - 1e-12)))


def axis_limits(*values: Any) -> tuple[float, float]:
    """Limits holding zero and the finite ``values`` (arrays of any shapes), each end
    rounded away from zero (:func:`rounded_up`); a negative end within 5% of the other
    becomes 5% of it (the jitter of a positive quantity about zero)."""
    v = np.concatenate([np.ravel(np.asarray(x, dtype=float)) for x in values])
    v = v[np.isfinite(v)]
    hi = float(v.max()) if v.size else 1.0
    lo = float(v.min()) if v.size else 0.0
    top = rounded_up(hi) if hi > 0 else 0.0
    bottom = -rounded_up(-lo) if lo < 0 else 0.0
    if 0 > lo >= -0.05 * top:
        bottom = -0.05 * top
    return (bottom, top) if top > bottom else (bottom, bottom + 1.0)


def _sticky(old: tuple[float, float], new: tuple[float, float]) -> tuple[float, float]:
    """``old`` while it holds ``new`` and ``new`` spans at least half of it, else ``new``
    (fewer redraws of the frame when the data move a little)."""
    inside = old[0] <= new[0] and new[1] <= old[1]
    return old if inside and new[1] - new[0] >= 0.5 * (old[1] - old[0]) else new


class LiveFigure:
    """A kept figure; :meth:`png` draws a :class:`~analysis.tuning.TuneResult` into it.

    Thread-safe: the notebook draws from slider callbacks and from the laser listener.
    ``frames`` counts the full redraws of the frame, ``blits`` the updates that reused it.
    """

    def __init__(self, width: float = 12.0, height: float = 6.6, dpi: int = 72) -> None:
        self._lock = threading.Lock()
        self.fig = Figure(figsize=(width, height), dpi=dpi)
        self.canvas = FigureCanvasAgg(self.fig)
        self.axes = self.fig.subplots(2, 3)
        self.fig.subplots_adjust(left=0.05, right=0.985, bottom=0.08, top=0.89,
                                 wspace=0.28, hspace=0.42)
        for ax, (title, xlabel, ylabel) in zip(self.axes.flat, _LABELS, strict=True):
            ax.set_xlabel(xlabel, fontsize=8, labelpad=1)
            ax.set_ylabel(ylabel, fontsize=8, labelpad=1)
            ax.set_title(title, fontsize=9)
            ax.tick_params(labelsize=7, pad=1)
            ax.xaxis.set_major_locator(MaxNLocator(TICKS))
            ax.yaxis.set_major_locator(MaxNLocator(TICKS))
            ax.grid(alpha=0.3)
        self.axes.flat[0].set_aspect("equal", adjustable="box")
        kw = {"color": "k", "ls": "--", "lw": 0.8, "animated": True}
        self._refs = [ax.plot([], [], **kw)[0] for ax in self.axes.flat[:5]]
        ex = self.axes.flat[5]
        self._disc = ex.plot([], [], color="C2", lw=1.0, animated=True)[0]
        self._eig = ex.plot([], [], "o", ms=4, color="C0", animated=True)[0]
        self._target = self.axes.flat[0].plot([], [], "k+", ms=8, animated=True)[0]
        self._lines: list[list[Any]] = []
        self._key: Any = None
        self._background: Any = None
        self.frames = self.blits = 0

    def _robots(self, n: int) -> None:
        if len(self._lines) == n:
            return
        for per in self._lines:
            for line in per:
                line.remove()
        self._lines = [[ax.plot([], [], lw=0.8, color=f"C{i % 10}", animated=True)[0]
                        for ax in self.axes.flat[:5]] for i in range(n)]
        self._key = None

    def png(self, res: TuneResult, title: str, redraw_frame: bool = False) -> bytes:
        """The figure of ``res`` as PNG bytes, headed ``title`` (``redraw_frame``: draw
        the frame anew even if it could be reused)."""
        a = res.run.arrays
        t, pose = a["t"], a["pose"]
        series = formation_series(t, pose, a["active"], a["target"])
        k = slice(None, None, max(1, -(-len(t) // POINTS)))
        windows = res.run.metrics["windows"]
        last = windows[-1] if windows else {}
        R = res.run.scenario.planner.R
        xy, (tx, ty) = pose[k, :, :2] / R, a["target"][-1] / R
        curves = [xy[..., 1], series["rho"][k] / R, series["gap_dist"][k] / R,
                  series["phase_rate"][k], wheel_speeds(res.run)[k]]
        circle = np.linspace(0.0, 2.0 * np.pi, 121)
        refs = [(tx + np.cos(circle), ty + np.sin(circle))]
        gap = last.get("consecutive_distance_expected")
        for value in (1.0, None if gap is None else gap / R,
                      last.get("angular_speed_expected"), res.wheel_limit):
            refs.append(([t[0], t[-1]], [value, value]) if value is not None else ([], []))
        with self._lock:
            self._robots(pose.shape[1])
            for i, per in enumerate(self._lines):
                per[0].set_data(xy[:, i, 0], curves[0][:, i])
                for line, y in zip(per[1:], curves[1:], strict=True):
                    line.set_data(t[k], y[:, i])
            for line, (x, y) in zip(self._refs, refs, strict=True):
                line.set_data(x, y)
            self._target.set_data([tx], [ty])
            reach = rounded_up(float(np.nanmax(np.abs([*xy.ravel(), abs(tx) + 1.0,
                                                        abs(ty) + 1.0]))))
            limits = [((-reach, reach), (-reach, reach))]
            for y, (_, ref) in zip(curves[1:], refs[1:], strict=True):
                # 5% above a reference line, so that it never lies on the frame
                limits.append(((float(t[0]), float(t[-1])),
                               axis_limits(y, 1.05 * np.asarray(ref, dtype=float))))
            if self._key is not None:  # keep limits that still hold the data well
                limits = [(xl if i else _sticky(old[0], xl), _sticky(old[1], yl))
                          for i, (old, (xl, yl)) in enumerate(zip(self._key[0], limits,
                                                                  strict=True))]
            eig_limits, eig_title = self._spectrum(res)
            key = (tuple(limits), eig_limits, eig_title, title, len(self._lines))
            if redraw_frame or key != self._key:
                for ax, (xl, yl) in zip(self.axes.flat, [*limits, eig_limits], strict=True):
                    ax.set_xlim(*xl)
                    ax.set_ylim(*yl)
                self.axes.flat[5].set_title(eig_title, fontsize=8)
                self.fig.suptitle(title, fontsize=10)
                self.canvas.draw()  # the frame: every artist but the animated ones
                self._background = self.canvas.copy_from_bbox(self.fig.bbox)
                self._key = key
                self.frames += 1
            else:
                self.canvas.restore_region(self._background)
                self.blits += 1
            for ax in self.axes.flat:
                for artist in ax.get_children():
                    if artist.get_animated():
                        ax.draw_artist(artist)
            w, h = self.canvas.get_width_height()
            image = Image.frombuffer("RGBA", (w, h), self.canvas.buffer_rgba(), "raw",
                                     "RGBA", 0, 1)
            buf = io.BytesIO()
            image.save(buf, format="PNG", compress_level=1)
        return buf.getvalue()

    def _spectrum(self, res: TuneResult) -> tuple[tuple[tuple[float, float], ...], str]:
        spec = res.spectrum
        if spec is None:
            self._eig.set_data([], [])
            self._disc.set_data([], [])
            return ((-1.0, 0.25), (-0.7, 0.7)), "eigenvalues: no ring (fewer than 2 robots)"
        self._eig.set_data(spec.eig.real, spec.eig.imag)
        r = 1.0 / spec.dt
        span = rounded_up(1.3 * max(float(np.max(np.abs(spec.eig))), 1e-9))
        # the Euler disc |1 + dt lambda| < 1, its part near the eigenvalues
        ang = np.linspace(-np.pi, np.pi, 721)
        x, y = -r + r * np.cos(ang), r * np.sin(ang)
        near = (np.abs(x) <= span) & (np.abs(y) <= span)
        self._disc.set_data(np.where(near, x, np.nan), np.where(near, y, np.nan))
        state = "stable" if spec.sampled_stable else "UNSTABLE"
        order = "order kept" if spec.order_kept else "order NOT kept"
        return (((-span, 0.25 * span), (-0.7 * span, 0.7 * span)),
                f"eigenvalues, n = {spec.n}: {state} at dt = {spec.dt:g} s, {order}")
