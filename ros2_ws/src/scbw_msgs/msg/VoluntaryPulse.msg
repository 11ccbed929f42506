# A voluntary pulse u_p superposed on the spinal pattern (Eqs. 27-28, Sections 3.2.1-3.2.2).
std_msgs/Header header
string id                        # free text, echoed in the status
float64 onset                    # s, simulated time the cortical pulse starts; < 0: at the next window
float64 duration                 # s, > 0
float64 amplitude                # u_p while on
bool right_active
MuscleSet right_weights          # W_V of the right leg
bool left_active
MuscleSet left_weights           # W_V of the left leg
bool right_threshold_override    # replace theta_th of Eq. 15 while the pulse is on
LegJoints right_threshold        # rad
bool left_threshold_override
LegJoints left_threshold         # rad
