# One leg at one instant.
LegJoints angle          # rad
LegJoints velocity       # rad/s
float64 contact          # R_t of Eq. 12: 1 on the ground, 0 in the air
ContactForce heel
ContactForce toe
