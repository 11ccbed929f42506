"""What each window puts on the graph's topics, shared by the ROS nodes and the headless
recorder so that both write the same bytes."""
from __future__ import annotations

from scbw_core import messages as M
from scbw_core.recording import McapRecorder, qos_yaml
from scbw_core.topics import TOPICS

LATCHED_DEPTH = {"/scbw/initial_state": 1, "/scbw/status": 100}     # transient local, keep last N
QOS = {t.name: qos_yaml(durability="transient_local" if t.name in LATCHED_DEPTH else "volatile",
                        history="keep_last" if t.name in LATCHED_DEPTH else "keep_all",
                        depth=LATCHED_DEPTH.get(t.name, 0)) for t in TOPICS}


def open_channels(rec: McapRecorder) -> None:
    for t in TOPICS:
        rec.channel(t.name, t.type, QOS[t.name])


def body_state(s, dt: float, last_window: bool = False) -> bytes:
    """BodyState bytes of body samples s (scbw_body.body_model.BodySamples)."""
    return M.body_state_bytes(s.step0, dt, s.q, s.qd, s.grf_x, s.grf_y, s.R_t, last_window)


def record_initial(rec: McapRecorder, s0, dt: float) -> None:
    rec.write("/scbw/initial_state", body_state(s0, dt), 0)


def record_window(rec: McapRecorder, k0: int, dt: float, s, u_alpha, u_desc, u_PG, u_p, last: bool) -> None:
    t = k0 * M.dt_ns_of(dt)
    rec.write("/scbw/body_state", body_state(s, dt, last), t)
    rec.write("/scbw/muscle_state", M.muscle_state_bytes(k0, dt, s.act, s.force), t)
    rec.write("/scbw/u_desc", M.muscle_command_bytes(k0, dt, u_desc), t)
    rec.write("/scbw/u_alpha", M.muscle_command_bytes(k0, dt, u_alpha), t)
    rec.write("/scbw/spinal_state", M.spinal_state_bytes(k0, dt, u_PG, u_p), t)
    rec.write("/clock", M.clock_bytes(t), t)
