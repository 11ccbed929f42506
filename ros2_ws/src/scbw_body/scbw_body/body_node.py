"""The body node: PyBullet body, muscles and ground (scbw_body.body_model.BodyModel).

Owns simulated time. Publishes the initial state, then for every window the body state,
muscle state and /clock; it takes the spinal node's alpha-motor commands for a window before
integrating it. Alone (e.g. on another machine of the ROS domain):

    python -m scbw_body.body_node --scenario normal_walking [--duration S] [--ros-args ...]
"""
from __future__ import annotations

import sys
import time

from scbw_core import cdr
from scbw_core import messages as M
from scbw_core.delay_line import window_steps
from scbw_core.node_common import (EXIT_FAILED, EXIT_OK, ScbwNode, load_or_exit, node_arguments, run_and_linger,
                                   run_node, spin_until)

from .body_model import BodyModel, end_message, warm_up

EXIT_FELL = 3
PROGRESS_EVERY_S = 5.0          # simulated seconds between progress lines


class BodyNode(ScbwNode):
    def __init__(self, params, duration: float, with_recorder: bool):
        peers = ["scbw_spinal", "scbw_supraspinal"] + (["scbw_recorder"] if with_recorder else [])
        super().__init__("scbw_body", peers)
        from rosgraph_msgs.msg import Clock
        from scbw_msgs.msg import BodyState, MuscleCommand, MuscleState

        self.params = params
        self.dt = params.simulation.dt
        self.dt_ns = M.dt_ns_of(self.dt)
        self.N = window_steps(params)
        self.total = int(round(duration / self.dt))
        self.model = BodyModel(params)
        self.commands: dict[int, bytes] = {}
        self.muscle_batches, self.clock_batches = M.Batcher(), M.Batcher()
        self.initial_pub = self.create_publisher(BodyState, "/scbw/initial_state")     # QoS: node_common.qos_for
        self.state_pub = self.create_publisher(BodyState, "/scbw/body_state")
        self.muscle_pub = self.create_publisher(MuscleState, "/scbw/muscle_state")
        self.clock_pub = self.create_publisher(Clock, "/clock")
        u_alpha = self.create_subscription(MuscleCommand, "/scbw/u_alpha", self._on_u_alpha, raw=True)
        self.ready_pubs = {self.state_pub: 2 + with_recorder, self.muscle_pub: int(with_recorder),
                           self.clock_pub: int(with_recorder)}
        self.ready_subs = {u_alpha: 1}
        warm_up(params)                 # compiled before this node first answers its peers

    def _on_u_alpha(self, data: bytes) -> None:
        try:
            first = cdr.decode(cdr.MUSCLE_COMMAND, data)["first_step"]
        except cdr.CdrError as exc:
            self.get_logger().error(f"malformed u_alpha window ignored: {exc}")
            return
        self.commands[first] = data

    def run(self, executor) -> int:
        self.status(self._RunStatus.STARTING, f"waiting for {', '.join(self.peers)}")
        spin_until(self, executor, lambda: self.ready() and self.peers_ready())
        s0 = self.model.initial_samples()
        self.initial_pub.publish(M.body_state_bytes(0, self.dt, s0.q, s0.qd, s0.grf_x, s0.grf_y, s0.R_t))
        self.status(self._RunStatus.RUNNING, f"{self.total} steps of {self.dt} s, windows of {self.N}")
        self.t_first = time.perf_counter()
        next_report = PROGRESS_EVERY_S
        while self.model.step < self.total:
            k0 = self.model.step
            n = min(self.N, self.total - k0)
            if not spin_until(self, executor, lambda: k0 in self.commands):
                return EXIT_FAILED
            u = cdr.muscle_values(cdr.decode(cdr.MUSCLE_COMMAND, self.commands.pop(k0))["samples"])
            if len(u) != n:
                self.status(self._RunStatus.FAILED, f"u_alpha window at step {k0} has {len(u)} samples, expected {n} "
                                                    "(do all nodes run with the same --duration?)")
                return EXIT_FAILED
            s = self.model.advance(u)                  # the last window may be shorter than N
            self.step = self.model.step
            fall, diverged = self.model.fall_in(s)
            last = fall is not None or self.model.step >= self.total
            self.state_pub.publish(M.body_state_bytes(k0, self.dt, s.q, s.qd, s.grf_x, s.grf_y, s.R_t, last))
            out = M.muscle_batch(self.muscle_batches, k0, self.dt, s.act, s.force, last)
            if out is not None:
                self.muscle_pub.publish(out[0])
            out = M.clock_batch(self.clock_batches, k0, self.dt, last)
            if out is not None:
                self.clock_pub.publish(out[0])
            t_sim = self.model.step * self.dt
            if t_sim >= next_report:
                next_report += PROGRESS_EVERY_S
                wall = time.perf_counter() - self.t_first
                print(f"  t = {t_sim:6.1f} s   distance {s.q[-1, 0]:6.2f} m   {t_sim / wall:5.1f}x real time",
                      file=sys.stderr, flush=True)
            if fall is not None:
                self.status(self._RunStatus.FELL, end_message((k0 + fall) * self.dt, diverged, 0.0))
                return EXIT_FELL
        self.status(self._RunStatus.FINISHED, end_message(None, False, self.model.step * self.dt))
        return EXIT_OK


def main(argv=None) -> int:
    args = node_arguments("scbw_body", argv)
    params = load_or_exit(args.scenario, "scbw_body")
    duration = args.duration or params.duration_s or 30.0

    return run_node(lambda: BodyNode(params, duration, not args.no_recorder), run_and_linger)


if __name__ == "__main__":
    sys.exit(main())
