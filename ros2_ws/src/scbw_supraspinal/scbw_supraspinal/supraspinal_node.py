"""The supraspinal node: the cerebro-cerebellar COM channels and the vestibulospinal reflex
(scbw_supraspinal.supraspinal.Supraspinal), with the T_spr, T_ves and T_Rt delay queues.

For window w it needs the body state of window w-1 (its inputs are delayed by at least a
window) and publishes u_d + u_ves of window w, which the spinal node delays by T_sp. Alone:

    python -m scbw_supraspinal.supraspinal_node --scenario normal_walking [--ros-args ...]
"""
from __future__ import annotations

import sys

from scbw_core import cdr
from scbw_core import messages as M
from scbw_core.delay_line import window_steps
from scbw_core.node_common import (EXIT_FAILED, EXIT_OK, ScbwNode, run_and_linger,
                                   load_or_exit, node_arguments, run_node, spin_until)

from .supraspinal import Supraspinal, warm_up


class SupraspinalNode(ScbwNode):
    def __init__(self, params, with_recorder: bool, duration: float):
        super().__init__("scbw_supraspinal", ["scbw_body", "scbw_spinal"] + (["scbw_recorder"] if with_recorder else []))
        from scbw_msgs.msg import BodyState, MuscleCommand

        self.params = params
        self.dt = params.simulation.dt
        self.dt_ns = M.dt_ns_of(self.dt)
        self.N = window_steps(params)
        self.total = int(round(duration / self.dt))      # the last window may be shorter than N
        self.supra: Supraspinal | None = None
        self.states: dict[int, bytes] = {}
        self.next_window = 0
        self.desc_pub = self.create_publisher(MuscleCommand, "/scbw/u_desc")           # QoS: node_common.qos_for
        subs = [self.create_subscription(BodyState, "/scbw/initial_state", self._on_initial, raw=True),
                self.create_subscription(BodyState, "/scbw/body_state", self._on_state, raw=True)]
        self.ready_pubs = {self.desc_pub: 1 + with_recorder}
        self.ready_subs = {s: 1 for s in subs}
        warm_up(params)                 # compiled before this node first answers its peers

    def _on_initial(self, data: bytes) -> None:
        if self.supra is None:
            s = M.body_arrays(cdr.decode(cdr.BODY_STATE, data)["samples"])
            self.supra = Supraspinal(self.params, s["theta"][0], s["theta_dot"][0], s["theta_tr"][0],
                                     s["theta_tr_dot"][0], s["R_t"][0])

    def _on_state(self, data: bytes) -> None:
        self.keep_window(cdr.BODY_STATE, self.states, data, "/scbw/body_state")

    def run(self, executor) -> int:
        spin_until(self, executor, lambda: self.supra is not None and self.ready())
        self.status(self._RunStatus.RUNNING)
        while True:
            k0 = self.next_window
            if k0 >= self.total:
                return EXIT_OK
            prev = k0 - self.N
            if not spin_until(self, executor, lambda: k0 == 0 or prev in self.states):
                break
            if k0 > 0:
                state = cdr.decode(cdr.BODY_STATE, self.states.pop(prev))
                if state["last_window"]:
                    return EXIT_OK                       # the body will not integrate another window
                s = M.body_arrays(state["samples"])
                self.supra.push_body(prev, s["theta"], s["theta_dot"], s["theta_tr"], s["theta_tr_dot"], s["R_t"])
            n = min(self.N, self.total - k0)
            if n <= 0:
                return EXIT_OK
            u_desc, _ = self.supra.descending(k0, n)
            self.desc_pub.publish(M.muscle_command_bytes(k0, self.dt, u_desc))
            self.next_window = self.step = k0 + n
        st = self.final_status
        return EXIT_OK if st is not None and st.state in (st.FINISHED, st.FELL) else EXIT_FAILED


def main(argv=None) -> int:
    args = node_arguments("scbw_supraspinal", argv)
    params = load_or_exit(args.scenario, "scbw_supraspinal")

    duration = args.duration or params.duration_s or 30.0
    return run_node(lambda: SupraspinalNode(params, not args.no_recorder, duration), run_and_linger)


if __name__ == "__main__":
    sys.exit(main())
