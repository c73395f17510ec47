"""ROS 2 bags of runs: ``encircle export`` writes one, ``encircle localize`` runs the
mutual localizer on one (docs/architecture.md, "ROS 2 bags")."""
