# The world's clock in lockstep mode. Key: encircle/step.
builtin_interfaces/Time stamp  # the step's simulated time
int64 step                     # control step k (t = k dt)
int32[] active                 # the robots taking part in this step (the target always does)
bool stop                      # true: the run is over, every process exits
