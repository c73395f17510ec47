# A robot's reference phase broadcast (encircle's PhaseMessage). Key: robot_<id>/radio/phase.
std_msgs/Header header   # stamp: the control step's simulated time
int64 step               # the control step it was sent at
int32 sender             # robot id (must match the key's id)
bool valid               # false: no belief yet, so no phase (its exosystem does not run)
float64 phase            # phi^r [rad]
float64 omega_r          # Omega^r [rad/s] (Version 3's agreement state; 0 otherwise)
float64 forcing          # Version 3 forcing term [rad/s] (0 otherwise)
