# Spinal pattern of both legs at one simulation step.
uint64 step
PulseSet right
PulseSet left
