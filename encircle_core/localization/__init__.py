"""Mutual localization (Fig. 1): multiple registration and the multi-hypothesis EKF.

A reconstruction of Franchi, Oriolo and Stegagno (2009), which the IFAC 2010 paper cites;
see the module notes of :mod:`.registration` and :mod:`.multi_ekf` for every choice made.
Frames: robot frames x forward, y left, origin at the reference point; SI units.
"""

from encircle_core.localization.dominance import (
    DominanceLog,
    true_dominates,
    true_hypothesis_fraction,
)
from encircle_core.localization.multi_ekf import MultiEKF, MultiEKFParams, odometry_cov
from encircle_core.localization.registration import (
    Hypothesis,
    RegistrationParams,
    marker_predictions,
    merge_duplicates,
    register,
    register_compiled,
    register_detections,
    two_point_cov,
    two_point_pose,
)
from encircle_core.localization.se2 import compose, inverse, relative_pose, transform

__all__ = [
    "DominanceLog", "true_dominates", "true_hypothesis_fraction",
    "MultiEKF", "MultiEKFParams", "odometry_cov",
    "Hypothesis", "RegistrationParams", "marker_predictions", "merge_duplicates", "register",
    "register_compiled", "register_detections",
    "two_point_cov", "two_point_pose",
    "compose", "inverse", "relative_pose", "transform",
]
