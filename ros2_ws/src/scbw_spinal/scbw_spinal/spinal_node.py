"""The spinal node: pattern generator, segmental reflex and alpha-motor summation
(scbw_spinal.spinal_cord.SpinalCord), with the T_pr and T_sp delay queues.

For window w it needs the body state of window w-1 and the descending command of window w-1
(both delayed by at least a window where the paper puts the delays) and publishes u_alpha of
window w. Voluntary pulses arrive on /scbw/voluntary_pulse; a malformed one is rejected with
a logged reason and a status message, and changes nothing. Alone:

    python -m scbw_spinal.spinal_node --scenario normal_walking [--ros-args ...]
"""
from __future__ import annotations

import sys

from scbw_core import cdr
from scbw_core import messages as M
from scbw_core.delay_line import window_steps
from scbw_core.node_common import (EXIT_FAILED, EXIT_OK, ScbwNode, run_and_linger,
                                   load_or_exit, node_arguments, run_node, spin_until)

from .pulse_message import from_message
from .spinal_cord import SpinalCord, warm_up
from .voluntary import PulseError


class SpinalNode(ScbwNode):
    def __init__(self, params, with_recorder: bool, duration: float):
        super().__init__("scbw_spinal", ["scbw_body", "scbw_supraspinal"] + (["scbw_recorder"] if with_recorder else []))
        from scbw_msgs.msg import BodyState, MuscleCommand, SpinalState, VoluntaryPulse

        self.params = params
        self.dt = params.simulation.dt
        self.dt_ns = M.dt_ns_of(self.dt)
        self.N = window_steps(params)
        self.total = int(round(duration / self.dt))      # the last window may be shorter than N
        self.cord: SpinalCord | None = None
        self.states: dict[int, bytes] = {}
        self.descending: dict[int, bytes] = {}
        self.next_window = 0                         # first step of the next u_alpha window
        self.batches = M.Batcher()
        self.u_alpha_pub = self.create_publisher(MuscleCommand, "/scbw/u_alpha")       # QoS: node_common.qos_for
        self.spinal_pub = self.create_publisher(SpinalState, "/scbw/spinal_state")
        subs = [self.create_subscription(BodyState, "/scbw/initial_state", self._on_initial, raw=True),
                self.create_subscription(BodyState, "/scbw/body_state", self._on_state, raw=True),
                self.create_subscription(MuscleCommand, "/scbw/u_desc", self._on_desc, raw=True)]
        self.create_subscription(VoluntaryPulse, "/scbw/voluntary_pulse", self._on_pulse)
        self.ready_pubs = {self.u_alpha_pub: 1 + with_recorder, self.spinal_pub: int(with_recorder)}
        self.ready_subs = {s: 1 for s in subs}
        warm_up(params)                 # compiled before this node first answers its peers

    def _on_initial(self, data: bytes) -> None:
        if self.cord is None:
            s0 = M.body_arrays(cdr.decode(cdr.BODY_STATE, data)["samples"])
            self.cord = SpinalCord(self.params, s0["theta"][0], s0["R_t"][0])

    def _on_state(self, data: bytes) -> None:
        self.keep_window(cdr.BODY_STATE, self.states, data, "/scbw/body_state")

    def _on_desc(self, data: bytes) -> None:
        self.keep_window(cdr.MUSCLE_COMMAND, self.descending, data, "/scbw/u_desc")

    def _on_pulse(self, msg) -> None:
        label = f"pulse '{msg.id}'" if msg.id else "pulse"
        try:
            pulse = from_message(msg, default_onset=self.next_window * self.dt, cord=self.cord)
        except PulseError as exc:
            self.status(self._RunStatus.PULSE_REJECTED, f"{label} rejected: {exc}")
            return
        except Exception as exc:             # whatever arrives, the walk goes on
            self.status(self._RunStatus.PULSE_REJECTED, f"{label} rejected: unreadable ({exc!r})")
            return
        if self.cord is None:
            self.status(self._RunStatus.PULSE_REJECTED, f"{label} rejected: the run has not started")
            return
        self.cord.add_pulse(pulse)
        self.status(self._RunStatus.PULSE_ACCEPTED,
                    f"{label}: onset {pulse.onset:.4f} s, duration {pulse.duration:.4f} s, amplitude {pulse.amplitude:g}, "
                    f"legs {', '.join(pulse.W_V)}")

    def _finish(self) -> int:
        """The run's last window has been computed: send the pattern's last batch."""
        out = self.batches.flush()
        if out is not None:
            self.spinal_pub.publish(M.spinal_state_bytes(out[0], self.dt, out[1], out[2]))
        return EXIT_OK

    def _ready(self, k0: int) -> bool:
        prev = k0 - self.N
        return k0 == 0 or (prev in self.states and (prev in self.descending or self._is_last(prev)))

    def _is_last(self, step0: int) -> bool:
        return bool(cdr.decode(cdr.BODY_STATE, self.states[step0])["last_window"])

    def run(self, executor) -> int:
        spin_until(self, executor, lambda: self.cord is not None and self.ready())
        self.status(self._RunStatus.RUNNING)
        while True:
            k0 = self.next_window
            if k0 >= self.total:
                return self._finish()
            if not spin_until(self, executor, lambda: self._ready(k0)):
                break                                   # the body has finished (or failed)
            prev = k0 - self.N
            if k0 > 0:                                   # window w-1 arrives in order: push it
                state = cdr.decode(cdr.BODY_STATE, self.states.pop(prev))
                if state["last_window"]:                 # the body will not integrate another window
                    return self._finish()
                s = M.body_arrays(state["samples"])
                self.cord.push_body(prev, s["theta"], s["R_t"])
                d = cdr.decode(cdr.MUSCLE_COMMAND, self.descending.pop(prev))
                self.cord.push_descending(prev, cdr.muscle_values(d["samples"]))
            n = min(self.N, self.total - k0)
            if n <= 0:
                return self._finish()
            u_alpha = self.cord.alpha_command(k0, n)
            self.u_alpha_pub.publish(M.muscle_command_bytes(k0, self.dt, u_alpha))
            out = M.spinal_batch(self.batches, k0, self.dt, self.cord.last_u_PG, self.cord.last_u_p, False)
            if out is not None:
                self.spinal_pub.publish(out[0])
            self.next_window = k0 + n
            self.step = k0 + n
        st = self.final_status
        return EXIT_OK if st is not None and st.state in (st.FINISHED, st.FELL) else EXIT_FAILED


def main(argv=None) -> int:
    args = node_arguments("scbw_spinal", argv)
    params = load_or_exit(args.scenario, "scbw_spinal")

    duration = args.duration or params.duration_s or 30.0
    return run_node(lambda: SpinalNode(params, not args.no_recorder, duration), run_and_linger)


if __name__ == "__main__":
    sys.exit(main())
