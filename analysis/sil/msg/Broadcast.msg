# One marker carrier's radio broadcast of a control period (encircle's Broadcast).
# Key: robot_<id>/radio/broadcast, or target/radio/broadcast for the cooperating target.
std_msgs/Header header   # stamp: the control step's simulated time; frame: the sender's base_link
int64 step               # the control step it was sent at
int32 sender             # robot id; -1 the target (must match the key's id)
int64 scan               # index of its latest scan (-1: none yet), counted from the run's start
bool has_detections      # false: no scan yet
float64[] points         # (k, 2) row-major: the detected marker centres [m] in the sender's frame
float64[] covariances    # (k, 2, 2) row-major: their covariances [m^2]
int64 first              # scan index of the first increment
float64[] increments     # (n, 3) row-major: odometry between consecutive scans (dx [m], dy [m], dtheta [rad])
bool has_partial         # false: no odometry since the latest scan
float64[3] partial       # odometry accumulated since the latest scan
bool has_estimate        # false: no estimate of the target (the target itself, a robot not localized yet)
int64 estimate_scan      # the scan of its target estimate
float64[3] estimate      # the target's pose (x [m], y [m], theta [rad]) in the sender's frame at that scan
int32 estimate_hops      # 0: from its own filter on the target; h + 1: through a teammate with h
