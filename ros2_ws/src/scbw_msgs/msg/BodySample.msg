# The body at one simulation step (state at the start of the step).
uint64 step                      # simulation step; t = step * dt
builtin_interfaces/Time stamp    # simulated time of the step
float64 hip_x                    # m, forward
float64 hip_z                    # m, up
float64 hip_x_velocity           # m/s
float64 hip_z_velocity           # m/s
float64 trunk_pitch              # rad, theta_tr of Eq. 24, forward +
float64 trunk_pitch_rate         # rad/s
LegState right
LegState left
