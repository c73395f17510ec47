"""python-control cross-checks of the SDP results (state-space models, ``c2d``,
``lyap``, ``dlyap``).

* Continuous: the Lyapunov equation ``(A + alpha I)'X + X (A + alpha I) = -I`` has a
  positive definite solution iff ``alpha`` is below the decay rate; so at a certified
  ``alpha`` ``X > 0``, and a little above the exact rate ``X`` is indefinite.
* Sampled data: ``control.sample_system(..., method="euler")`` reproduces the planner's
  Euler map ``I + h A``; ``dlyap`` gives ``X > 0`` with ``M'XM - X = -I`` iff the map is
  Schur stable.
"""

from __future__ import annotations

import control
import numpy as np


def lyap_pd(A: np.ndarray, alpha: float) -> tuple[bool, float]:
    """Solve ``(A + alpha I)'X + X(A + alpha I) + I = 0`` with ``control.lyap``; returns
    ``(X > 0, lambda_min(X))``."""
    As = A + alpha * np.eye(A.shape[0])
    X = control.lyap(As.T, np.eye(A.shape[0]))
    lmin = float(np.linalg.eigvalsh(0.5 * (X + X.T))[0])
    return lmin > 0, lmin


def euler_c2d(A: np.ndarray, h: float) -> np.ndarray:
    """``A_d`` of ``control.sample_system(ss(A, I, I, 0), h, method="euler")``."""
    sys = control.ss(A, np.eye(A.shape[0]), np.eye(A.shape[0]), 0)
    return np.asarray(control.sample_system(sys, h, method="euler").A)


def dlyap_pd(M: np.ndarray) -> tuple[bool, float]:
    """Solve ``M'XM - X + I = 0`` with ``control.dlyap``; returns ``(X > 0, lambda_min)``."""
    X = control.dlyap(M.T, np.eye(M.shape[0]))
    lmin = float(np.linalg.eigvalsh(0.5 * (X + X.T))[0])
    return lmin > 0, lmin


def c2d(A: np.ndarray, h: float, method: str) -> np.ndarray:
    """``A_d`` of ``control.sample_system(ss(A, I, I, 0), h, method=method)`` (``euler``,
    ``zoh``, ...)."""
    sys = control.ss(A, np.eye(A.shape[0]), np.eye(A.shape[0]), 0)
    return np.asarray(control.sample_system(sys, h, method=method).A)
