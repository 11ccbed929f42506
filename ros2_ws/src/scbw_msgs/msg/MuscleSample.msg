# One value per muscle of both legs at one simulation step.
uint64 step
MuscleSet right
MuscleSet left
