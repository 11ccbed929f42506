"""What each window puts on the graph's topics, shared by the ROS nodes and the headless
recorder so that both write the same bytes."""
from __future__ import annotations

from scbw_core import messages as M
from scbw_core.messages import clock_batch, muscle_batch, spinal_batch
from scbw_core.recording import McapRecorder, qos_yaml
from scbw_core.topics import CLOCK_DEPTH, HEARTBEAT_DEPTH, TOPICS

LATCHED_DEPTH = {"/scbw/initial_state": 1, "/scbw/status": 100}     # transient local, keep last N
KEEP_LAST_DEPTH = {**LATCHED_DEPTH, "/clock": CLOCK_DEPTH,           # the others keep all
                   "/scbw/heartbeat": HEARTBEAT_DEPTH}
BEST_EFFORT = {"/scbw/heartbeat"}                                     # the others are reliable
QOS = {t.name: qos_yaml(reliability="best_effort" if t.name in BEST_EFFORT else "reliable",
                        durability="transient_local" if t.name in LATCHED_DEPTH else "volatile",
                        history="keep_last" if t.name in KEEP_LAST_DEPTH else "keep_all",
                        depth=KEEP_LAST_DEPTH.get(t.name, 0)) for t in TOPICS}


def open_channels(rec: McapRecorder) -> None:
    for t in TOPICS:
        rec.channel(t.name, t.type, QOS[t.name])


def body_state(s, dt: float, last_window: bool = False) -> bytes:
    """BodyState bytes of body samples s (scbw_body.body_model.BodySamples)."""
    return M.body_state_bytes(s.step0, dt, s.q, s.qd, s.grf_x, s.grf_y, s.R_t, last_window)


def record_initial(rec: McapRecorder, s0, dt: float) -> None:
    rec.write("/scbw/initial_state", body_state(s0, dt), 0)


class WindowRecorder:
    """The headless run's side of the graph's topics: the same messages, batched alike."""

    def __init__(self, rec: McapRecorder):
        self.rec = rec
        self.muscles, self.spinal, self.clock = M.Batcher(), M.Batcher(), M.Batcher()

    def window(self, k0: int, dt: float, s, u_alpha, u_desc, u_PG, u_p, last: bool) -> None:
        rec = self.rec
        t = k0 * M.dt_ns_of(dt)
        rec.write("/scbw/body_state", body_state(s, dt, last), t)
        rec.write("/scbw/u_desc", M.muscle_command_bytes(k0, dt, u_desc), t)
        rec.write("/scbw/u_alpha", M.muscle_command_bytes(k0, dt, u_alpha), t)
        for topic, out in (("/scbw/muscle_state", muscle_batch(self.muscles, k0, dt, s.act, s.force, last)),
                           ("/scbw/spinal_state", spinal_batch(self.spinal, k0, dt, u_PG, u_p, last)),
                           ("/clock", clock_batch(self.clock, k0, dt, last))):
            if out is not None:
                rec.write(topic, out[0], out[1])
