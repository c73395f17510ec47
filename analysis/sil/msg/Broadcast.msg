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
