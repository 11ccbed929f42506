# A window of consecutive body samples (published once per window of N steps).
std_msgs/Header header           # stamp: simulated time of the first sample
uint64 first_step
float64 dt                       # s, simulation step
bool last_window                 # true on the run's last window (it ended, or the body fell)
BodySample[] samples
