"""Scene geometry in the laser's scan plane: markers, walls and posts as segments.

What the laser sees
-------------------
Only what intersects the horizontal scan plane. The model (every number a parameter):

* **Robot body.** A Khepera III body (diameter about 0.13 m) is *below* the scan plane: it
  neither occludes nor returns. The laser sits on top at the robot's reference point
  (the wheel-axis midpoint), which is therefore the origin of the robot/sensor frame
  (x forward, y left).
* **Marker.** Each marker carrier (robot or target) has a vertical flat cardboard square
  in the scan plane: a thin rectangle ``width`` x ``thickness`` whose centre is at
  ``(offset, 0)`` in the carrier's frame (behind the laser by default) and whose face
  normal makes the angle ``yaw`` with the carrier's x axis. With the defaults the whole
  marker is in its own laser's rear blind zone (bearing > 120 deg), and ray casting also
  excludes a robot's own marker explicitly (segment ``owner``), so a robot never sees
  itself whatever the parameters.
* **Obstacles.** Walls (segments) and posts (thin-walled squares). Posts of marker size
  cannot be told from markers by the detector.

A :class:`Scene` is a flat array of segments with labels, built from poses vectorized.
Units: m, rad. World frame: x right, y up.

For a few carriers (the laser loop's case, every scan), :func:`scene_segments` builds the
markers with scalar ``math`` instead of array operations: the same operations in the same
order, so the same numbers (tested), about ten times faster.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from encircle_core.errors import ConfigError
from encircle_core.parameters import Positive, check_fields

__all__ = ["MarkerParams", "Scene", "rectangles", "box_walls", "square_posts",
           "scene_segments", "KIND_MARKER", "KIND_WALL", "KIND_POST", "ENVIRONMENT"]

KIND_MARKER, KIND_WALL, KIND_POST = 0, 1, 2
ENVIRONMENT = -1  # owner label of segments that belong to no marker carrier


@dataclass(frozen=True)
class MarkerParams:
    """The cardboard marker carried by every robot and by the target.

    Parameters
    ----------
    width
        Side of the square [m] (about 0.12 m); its indentation in a scan is 1-12 cm wide
        depending on the viewing angle.
    thickness
        Cardboard thickness [m].
    offset
        x of the marker centre in the carrier's frame [m] (negative: behind the laser).
    yaw
        Angle of the marker's face normal from the carrier's x axis [rad]; 0 means the
        square spans the robot's width (face-on when seen from ahead or behind).
    """

    width: Positive = 0.12
    thickness: Positive = 0.003
    offset: float = -0.05
    yaw: float = 0.0

    def __post_init__(self) -> None:
        check_fields(self, "MarkerParams")  # offset and yaw: finite, as every number

    def centres(self, poses: ArrayLike) -> NDArray[np.float64]:
        """World positions ``(N, 2)`` of the marker centres of carriers at ``poses (N, 3)``."""
        p = np.atleast_2d(np.asarray(poses, dtype=float))
        c, s = np.cos(p[:, 2]), np.sin(p[:, 2])
        return p[:, :2] + self.offset * np.stack([c, s], axis=-1)


@dataclass(frozen=True)
class Scene:
    """Segments of the scan plane with labels.

    Attributes
    ----------
    segments
        ``(S, 2, 2)`` endpoints [m], world frame: ``segments[s, k]`` is endpoint k.
    owner
        ``(S,)`` int: index of the marker carrier the segment belongs to, or
        ``ENVIRONMENT`` (-1). Ray casting from carrier r ignores segments with owner r.
    kind
        ``(S,)`` int: ``KIND_MARKER``, ``KIND_WALL`` or ``KIND_POST``.
    marker_centres
        ``(N, 2)`` true marker centres of the carriers (ground truth for tests/statistics).
    post_centres
        ``(P, 2)`` true centres of the posts.
    """

    segments: NDArray[np.float64]
    owner: NDArray[np.int64]
    kind: NDArray[np.int64]
    marker_centres: NDArray[np.float64]
    post_centres: NDArray[np.float64]


def rectangles(centres: ArrayLike, half_x: ArrayLike, half_y: ArrayLike,
               yaws: ArrayLike) -> NDArray[np.float64]:
    """Outlines of rectangles as ``(4 M, 2, 2)`` segments, vectorized.

    Parameters
    ----------
    centres
        ``(M, 2)`` centres [m].
    half_x, half_y
        Half-extents [m] along the rectangle's own x and y axes, scalars or ``(M,)``.
    yaws
        ``(M,)`` or scalar orientation of the rectangle's x axis [rad].

    Returns
    -------
    Segments ordered rectangle by rectangle, four sides each, corners shared exactly.
    """
    c = np.atleast_2d(np.asarray(centres, dtype=float))
    m = c.shape[0]
    hx = np.broadcast_to(np.asarray(half_x, dtype=float), (m,))
    hy = np.broadcast_to(np.asarray(half_y, dtype=float), (m,))
    yaw = np.broadcast_to(np.asarray(yaws, dtype=float), (m,))
    sx = np.array([1.0, -1.0, -1.0, 1.0])
    sy = np.array([1.0, 1.0, -1.0, -1.0])
    lx = sx[None, :] * hx[:, None]  # (M, 4) corners in the rectangle frame
    ly = sy[None, :] * hy[:, None]
    cy, sn = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    corners = np.stack([c[:, :1] + cy * lx - sn * ly, c[:, 1:] + sn * lx + cy * ly], axis=-1)
    nxt = np.roll(corners, -1, axis=1)
    return np.stack([corners, nxt], axis=2).reshape(4 * m, 2, 2)


def box_walls(xmin: float, ymin: float, xmax: float, ymax: float) -> NDArray[np.float64]:
    """The four walls of an axis-aligned arena as ``(4, 2, 2)`` segments."""
    if not (xmin < xmax and ymin < ymax):
        raise ConfigError(f"arena bounds must satisfy xmin < xmax, ymin < ymax, got "
                          f"({xmin}, {ymin}, {xmax}, {ymax})")
    return rectangles([[(xmin + xmax) / 2, (ymin + ymax) / 2]], (xmax - xmin) / 2,
                      (ymax - ymin) / 2, 0.0)


def square_posts(centres: ArrayLike, sides: ArrayLike, yaws: ArrayLike = 0.0
                 ) -> NDArray[np.float64]:
    """Square posts of side ``sides`` [m] as ``(4 P, 2, 2)`` segments."""
    s = np.asarray(sides, dtype=float)
    return rectangles(centres, s / 2, s / 2, yaws)


def scene_segments(poses: ArrayLike, marker: MarkerParams = MarkerParams(),
                   walls: ArrayLike | None = None, posts: ArrayLike | None = None,
                   post_side: float | ArrayLike = 0.08, post_yaw: float | ArrayLike = 0.0
                   ) -> Scene:
    """Build the scene from the poses of every marker carrier (robots and target).

    Parameters
    ----------
    poses
        ``(N, 3)`` world poses ``x, y, theta`` of the marker carriers. Carrier i owns the
        segments of its marker (``owner == i``); pass a robot's index as the ray caster's
        ``exclude`` so that it does not see its own marker.
    marker
        Marker geometry (same for every carrier, the target included).
    walls
        ``(W, 2, 2)`` wall segments [m], or None.
    posts
        ``(P, 2)`` centres of square posts [m], or None.
    post_side, post_yaw
        Side [m] and orientation [rad] of the posts (scalar or ``(P,)``).

    Returns
    -------
    :class:`Scene` with markers first (4 per carrier), then walls, then posts.
    """
    p = np.asarray(poses, dtype=float).reshape(-1, 3)
    if not np.all(np.isfinite(p)):
        raise ConfigError("scene poses must be finite")
    n = p.shape[0]
    if 0 < n <= _FEW:
        centres, segs = _few_markers(p, marker)
        parts = [segs]
    else:
        centres = marker.centres(p) if n else np.zeros((0, 2))
        parts = [rectangles(centres, marker.thickness / 2, marker.width / 2,
                            p[:, 2] + marker.yaw)] if n else []
    owner = [np.repeat(np.arange(n), 4)]
    kind = [np.full(4 * n, KIND_MARKER)]
    if walls is not None:
        w = np.asarray(walls, dtype=float).reshape(-1, 2, 2)
        parts.append(w)
        owner.append(np.full(len(w), ENVIRONMENT))
        kind.append(np.full(len(w), KIND_WALL))
    post_c = np.zeros((0, 2))
    if posts is not None:
        post_c = np.asarray(posts, dtype=float).reshape(-1, 2)
        ps = square_posts(post_c, post_side, post_yaw)
        parts.append(ps)
        owner.append(np.full(len(ps), ENVIRONMENT))
        kind.append(np.full(len(ps), KIND_POST))
    segs = np.concatenate(parts) if parts else np.zeros((0, 2, 2))
    return Scene(segments=segs, owner=np.concatenate(owner).astype(np.int64),
                 kind=np.concatenate(kind).astype(np.int64), marker_centres=centres,
                 post_centres=post_c)


_FEW = 16  # up to this many carriers, markers are built by _few_markers
_CORNERS = ((1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0))  # as in rectangles()


def _few_markers(p: NDArray[np.float64], marker: MarkerParams
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:meth:`MarkerParams.centres` and their :func:`rectangles`, with scalar ``math``."""
    hx, hy = marker.thickness / 2, marker.width / 2
    centres, segs = [], []
    for x, y, th in p.tolist():
        cx = x + marker.offset * math.cos(th)
        cy = y + marker.offset * math.sin(th)
        yaw = th + marker.yaw
        cw, sw = math.cos(yaw), math.sin(yaw)
        corners = [(cx + cw * (sx * hx) - sw * (sy * hy), cy + sw * (sx * hx) + cw * (sy * hy))
                   for sx, sy in _CORNERS]
        centres.append((cx, cy))
        segs.extend((corners[k], corners[(k + 1) % 4]) for k in range(4))
    return np.array(centres), np.array(segs)
