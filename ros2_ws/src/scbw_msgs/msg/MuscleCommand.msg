# A window of per-muscle commands: u_alpha (Eq. 26/28, spinal -> body) or u_desc before its
# transmission delay T_sp (Eq. 25, supraspinal -> spinal), one sample per step.
std_msgs/Header header           # stamp: simulated time of the first sample
uint64 first_step
MuscleSample[] samples
