"""The SCBW graph's topics: one table for the nodes, the recorder, replay and the docs."""
from __future__ import annotations

from dataclasses import dataclass

# /clock keeps only its last CLOCK_DEPTH messages (reliable): see node_common.QOS_CLOCK
CLOCK_DEPTH = 1000
# /scbw/heartbeat is best effort, keeping its last HEARTBEAT_DEPTH messages: see node_common.QOS_HEARTBEAT
HEARTBEAT_DEPTH = 10


@dataclass(frozen=True)
class Topic:
    name: str
    type: str
    rate: str
    publisher: str
    subscribers: str
    delay: str
    windowed: bool = False        # carries windows of samples
    windows_per_message: int = 1  # recording-only topics join Batcher.EVERY windows


TOPICS = [
    Topic("/scbw/initial_state", "scbw_msgs/msg/BodyState", "once, at start (transient local)", "scbw_body",
          "scbw_spinal, scbw_supraspinal, recorder", "- (the delay lines' history before t = 0)"),
    Topic("/scbw/body_state", "scbw_msgs/msg/BodyState", "1 per window (N = 30 steps of 0.5 ms: 66.7 Hz sim time)",
          "scbw_body", "scbw_spinal, scbw_supraspinal, recorder",
          "T_pr in scbw_spinal (Eq. 15); T_spr, T_ves, T_Rt in scbw_supraspinal (Eqs. 19, 23, 24)", True),
    Topic("/scbw/muscle_state", "scbw_msgs/msg/MuscleState", "1 per 4 windows (16.7 Hz sim time)", "scbw_body",
          "recorder", "-", True, 4),
    Topic("/scbw/u_desc", "scbw_msgs/msg/MuscleCommand", "1 per window", "scbw_supraspinal", "scbw_spinal, recorder",
          "T_sp in scbw_spinal (Eq. 25)", True),
    Topic("/scbw/u_alpha", "scbw_msgs/msg/MuscleCommand", "1 per window", "scbw_spinal", "scbw_body, recorder",
          "none (the spinal cord drives the muscles directly; EC(s) lags them)", True),
    Topic("/scbw/spinal_state", "scbw_msgs/msg/SpinalState", "1 per 4 windows", "scbw_spinal", "recorder", "-", True, 4),
    Topic("/clock", "rosgraph_msgs/msg/Clock", "1 per 4 windows (the first step's time)", "scbw_body", "tools, recorder",
          "-", True, 4),
    Topic("/scbw/voluntary_pulse", "scbw_msgs/msg/VoluntaryPulse", "on demand", "scbw pulse (any node)",
          "scbw_spinal, recorder", "T_sp in scbw_spinal (Eq. 27)"),
    Topic("/scbw/status", "scbw_msgs/msg/RunStatus", "on events", "every node", "every node, launcher, recorder", "-"),
    Topic("/scbw/heartbeat", "scbw_msgs/msg/RunStatus", "4 Hz wall clock", "every node", "every node, recorder", "-"),
]
BY_NAME = {t.name: t for t in TOPICS}
