# A window of pattern-generator pulses (one sample per step).
std_msgs/Header header
uint64 first_step
SpinalSample[] samples
