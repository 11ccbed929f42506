# What a node reports about the run.
uint8 STARTING=0
uint8 RUNNING=1
uint8 FINISHED=2
uint8 FELL=3
uint8 FAILED=4
uint8 PULSE_ACCEPTED=5
uint8 PULSE_REJECTED=6
std_msgs/Header header
string node
uint8 state
uint64 step
string message
float64 wall_time                # s of wall clock this node has been stepping the run (0 if not applicable)
