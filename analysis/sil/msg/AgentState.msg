# What a robot's software tells the world after acting, for the recorder. Key: robot_<id>/agent_state.
std_msgs/Header header   # stamp: the control step's simulated time
int64 step               # the control step acted on
int32 robot              # robot id (must match the key's id)
bool has_belief          # false: no pose in the target's frame yet (it stands still)
float64[3] polar         # its belief (rho [m], gamma [rad], phi [rad]) about the target
float64 rho_r            # its reference radius rho^r [m] before the step
float64 phi_r            # its reference phase phi^r [rad] before the step
float64 omega_r          # its Omega^r [rad/s] before the step
float64 v                # the wheel command's forward speed [m/s] (also on robot_<id>/cmd_vel)
float64 omega            # the wheel command's turn rate [rad/s]
uint32 hypotheses        # how many hypotheses its multi-EKFs hold
