"""Sensing (Fig. 1, left): scene geometry, laser, robot detector, radio, perception set.

Units are SI (m, s, rad). World frame: x right, y up. Robot frame: origin at the laser
(the robot's reference point), x forward, y left. Every random draw comes from a
``numpy.random.Generator`` passed in.
"""

from encircle_core.sensing.detector import (
    Detections,
    DetectorParams,
    Features,
    detect,
    extract_features,
)
from encircle_core.sensing.evaluation import marker_trials, nees_test, rate_by_bin
from encircle_core.sensing.laser import LaserParams, add_noise, scan, true_ranges
from encircle_core.sensing.perception import PerceptionSet
from encircle_core.sensing.radio import (
    Message,
    Radio,
    RadioParams,
    check_dp_inside_dc,
    link_graph,
    reachability,
)
from encircle_core.sensing.raycast import cast_rays, cast_rays_bruteforce, cast_rays_reference
from encircle_core.sensing.scene import (
    MarkerParams,
    Scene,
    box_walls,
    rectangles,
    scene_segments,
    square_posts,
)

__all__ = [
    "DetectorParams", "Detections", "Features", "detect", "extract_features",
    "marker_trials", "nees_test", "rate_by_bin",
    "Message", "Radio", "RadioParams", "check_dp_inside_dc", "link_graph", "reachability",
    "LaserParams", "add_noise", "scan", "true_ranges", "PerceptionSet",
    "cast_rays", "cast_rays_bruteforce", "cast_rays_reference",
    "MarkerParams", "Scene", "box_walls", "rectangles", "scene_segments", "square_posts",
]
