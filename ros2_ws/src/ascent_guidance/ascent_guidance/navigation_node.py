"""ROS node ``navigation``: /vehicle/state (truth) -> /nav/state (estimate).

Thin wrapper around :class:`ascent_guidance.fsw.Navigator` (parameters = the fields of
:class:`~ascent_guidance.fsw.NavConfig`, see config/navigation_params.yaml, plus
``vehicle_file``, '' = the X-33: the vehicle whose gravity model and h_RL10 the navigation
filter uses, the same file as the simulator's and guidance's). A repeated
state with an already processed stamp (lockstep re-send) re-publishes the estimate for that
stamp unchanged and draws no new noise.
"""
from __future__ import annotations

import dataclasses

from rclpy.node import Node

from ascent_msgs.msg import NavState, VehicleState

from . import lockstep as ls
from .fsw import NavConfig, Navigator
from .fsw.config import from_mapping
from .fsw.errors import FswConfigError
from .fsw.wire import fill_nav_state, header_ns, truth_sample_from_msg

_DEFAULTS = {f.name: (list(f.default) if isinstance(f.default, tuple) else f.default)
             for f in dataclasses.fields(NavConfig)}


class NavigationNode(Node):
    def __init__(self) -> None:
        super().__init__("navigation", automatically_declare_parameters_from_overrides=False,
                         start_parameter_services=False)
        values = {k: ls.declare(self, k, v) for k, v in _DEFAULTS.items()}
        vehicle_file = ls.declare(self, "vehicle_file", "")
        ls.check_no_unknown(self, {**_DEFAULTS, "vehicle_file": ""})
        if not isinstance(vehicle_file, str):
            raise FswConfigError("navigation.vehicle_file: expected a string path ('' = X-33)")
        if isinstance(values.get("seed"), float) and values["seed"].is_integer():
            values["seed"] = int(values["seed"])
        self.config = from_mapping(NavConfig, values, source="navigation")
        vehicle = None
        if self.config.filter != "none":
            from vehicle_sim.vehicle import load_vehicle
            vehicle = load_vehicle(vehicle_file or None)
        self.navigator = Navigator(self.config, vehicle=vehicle)
        self._last_msg: NavState | None = None
        self._last_ns: int | None = None
        self.pub = self.create_publisher(NavState, ls.TOPIC_NAV, ls.qos_stream())
        self.sub = self.create_subscription(VehicleState, ls.TOPIC_STATE, self._on_state,
                                            ls.qos_stream())
        self.get_logger().info(f"navigation ready ({'perfect' if self.config.perfect else self.config})")

    def _on_state(self, msg: VehicleState) -> None:
        t_ns = header_ns(msg)
        if self._last_ns is not None and t_ns <= self._last_ns:
            if t_ns == self._last_ns and self._last_msg is not None:
                self.pub.publish(self._last_msg)          # lockstep re-send: same answer
            return
        # the MECO sample ends the stream: always answered (monitors wait for it)
        est = self.navigator.update(truth_sample_from_msg(msg),
                                    force=msg.phase == VehicleState.PHASE_MECO)
        if est is None:                    # no estimate due at this stamp (rate_hz)
            self._last_ns, self._last_msg = t_ns, None
            return
        out = NavState()
        fill_nav_state(out, est, ls.FRAME_ID)
        self._last_ns, self._last_msg = t_ns, out
        self.pub.publish(out)


def main(args=None) -> int:
    return ls.run_node(NavigationNode, "navigation", argv=args)


if __name__ == "__main__":
    raise SystemExit(main())
