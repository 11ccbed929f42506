# A voluntary pulse u_p superposed on the spinal pattern (Eqs. 27-28, Sections 3.2.1-3.2.2).
std_msgs/Header header
string id                        # free text, echoed in the status
uint8 ONSET_AT_TIME = 0          # onset_mode: at `onset`
uint8 ONSET_NEXT_SWING_RIGHT = 1 # at the right leg's next swing onset (u_PG,3 switching on) after the
uint8 ONSET_NEXT_SWING_LEFT = 2  #   spinal node takes the pulse (the left leg's); `onset` is not read
uint8 onset_mode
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
