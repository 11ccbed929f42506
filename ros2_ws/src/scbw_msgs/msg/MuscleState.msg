# A window of muscle activations act (Eqs. 2-3) and forces F (Eq. 10, N), one sample per step.
std_msgs/Header header
uint64 first_step
MuscleSample[] activation
MuscleSample[] force
