"""Lockstep sim-time protocol of the SIL stack: topics, QoS and the shared node main loop.

It lives in vehicle_sim (the node that owns /clock), so vehicle_sim imports nothing from
ascent_guidance; ``ascent_guidance.lockstep`` re-exports every name for the other nodes.
rclpy is imported inside the functions that need it, so importing this module needs no ROS.

Design (deterministic flights whatever the machine load, as fast as the machine allows):

The simulator (``vehicle_sim``) owns /clock and a sync grid t_k = k * period (integer ns,
0.1 s by default). For every k:

1. vehicle_sim publishes ``/vehicle/state`` stamped t_k, then ``/clock`` = t_k.
2. navigation turns the state into ``/nav/state`` stamped t_k (idempotent: a repeated
   state with the same stamp re-publishes the same estimate, it draws no new noise).
3. guidance's ROS timers (1 s command, 10 s re-solve, on sim time) fire when /clock reaches
   their time. A timer that fires before ``/nav/state`` for that time has arrived is
   *deferred* until it arrives, so the timer at t always sees nav(t), whatever the order of
   delivery of /clock and /nav/state (the "two phases": nav for t, then the clock at t).
   Both timers call ``GuidanceScheduler.step(t)``, which is idempotent per t and does the
   re-solve before the command, so the order in which the executor runs them is irrelevant.
4. guidance publishes its ack on ``/lockstep/guidance`` (``sensor_msgs/TimeReference``):
   ``header.stamp`` = D, the sim time it has completed (nav received, clock seen, no timer
   due or deferred); ``time_ref`` = C, the stamp of the last attitude command it published;
   ``source`` = ``"guidance next_due_ns=N"``, N = the time its next timer is due (lookahead:
   nothing can happen in guidance before N, so it need not be consulted before then).
5. vehicle_sim may advance past t_k when (D >= t_k or t_k < N) and it has received the
   command stamped C (topics are not ordered with respect to each other); it then applies
   the latest command and advances to t_{k+1}. So it waits only at guidance's due times
   (every 1 s), while nav and the recorders stream along. While it waits it re-publishes
   state and clock for t_k every ``resend_period_s`` of wall time (this covers discovery at
   start-up; duplicates are ignored downstream), and gives up after ``ack_timeout_s``.
   Commands are issued only at due times, where the simulator waits, so the command applied
   on [t_k, t_k+1) is the same as offline whatever the message timing: bit-identical runs.

After MECO vehicle_sim publishes one last /vehicle/state with phase MECO (stamped at the
MECO time), which closes the stream for monitors, and the MECO /vehicle/events message.
Before lift-off guidance computes the launch solution (cold solve) and publishes the t = 0
command (transient local, so a late-joining simulator still receives it); the ack for t = 0
refers to it. Free-running mode (``lockstep: false``): the simulator does not wait; it paces
the grid at ``real_time_factor`` x wall time and applies whatever command has arrived (not
deterministic: a solve's wall time delays its command in sim time).

Pitfalls handled (docs ENVIRONMENT.md): no timer fires before the first /clock (the t = 0
command is not timer driven); the clock steps by one sync period, never coarser than the
shortest timer period; SingleThreadedExecutor only (Multi loses sim-time firings).
"""
from __future__ import annotations

import signal

from .simtime import ns_to_stamp, stamp_to_ns

TOPIC_CLOCK = "/clock"
TOPIC_STATE = "/vehicle/state"
TOPIC_EVENTS = "/vehicle/events"
TOPIC_NAV = "/nav/state"
TOPIC_COMMAND = "/guidance/attitude_command"
TOPIC_SOLUTION = "/guidance/solution"
TOPIC_ACK_GUIDANCE = "/lockstep/guidance"
FRAME_ID = "launch_inertial"

# Deep reliable histories: a slow recorder / monitor still receives every sample
# (a whole flight is ~3000 syncs at 10 Hz).
_DEEP = 20000


def qos_stream(depth: int = _DEEP):
    """/vehicle/state, /nav/state: reliable, volatile, deep keep-last."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


def qos_latched(depth: int = 1000):
    """/guidance/attitude_command, /guidance/solution, /vehicle/events: reliable, transient
    local (a late joiner gets the history), keep-last depth."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def qos_clock():
    """/clock publisher: reliable (compatible with the best-effort depth-1 subscribers)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


def qos_ack():
    """/lockstep/*: reliable, transient local, depth 1 (the latest ack is what counts)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


ACK_SOURCE = "guidance"


class NodeConfigError(ValueError):
    """A node parameter that no config dataclass knows (one line; ``run_node`` exits 2)."""


def encode_ack_source(next_due_ns: int) -> str:
    """``TimeReference.source`` of an ack: ``guidance next_due_ns=<int>``."""
    return f"{ACK_SOURCE} next_due_ns={int(next_due_ns)}"


def decode_ack_source(source: str) -> int | None:
    """The announced next due time [ns], or None (then: due at the next sync)."""
    for part in source.split():
        if part.startswith("next_due_ns="):
            try:
                return int(part.split("=", 1)[1])
            except ValueError:
                return None
    return None


def set_stamp(stamp, t_ns: int) -> None:
    """Fill a builtin_interfaces/Time from integer ns."""
    stamp.sec, stamp.nanosec = ns_to_stamp(t_ns)


def get_ns(stamp) -> int:
    """Integer ns of a builtin_interfaces/Time."""
    return stamp_to_ns(stamp.sec, stamp.nanosec)


# seconds the middleware teardown (remove_node, destroy_node, rclpy.shutdown) may take after
# the node's own work is done (its close()) before the process exits anyway: a FastDDS
# destruction can hang, rarely (eProsima/Fast-DDS#235; seen once in this project's SIL
# tests, vehicle_sim killed 10 s after SIGTERM by scripts/fly's stop); shorter than that stop
TEARDOWN_TIMEOUT_S = 5.0


def exit_if_teardown_hangs(name: str, rc: int, timeout_s: float = TEARDOWN_TIMEOUT_S):
    """Arm a daemon timer that ends the process with exit code ``rc`` (a warning line on
    stderr first) unless it is cancelled within ``timeout_s``: started when only the
    middleware teardown is left, so nothing the node records is cut short. Returns the
    timer (``cancel()`` it when the teardown returned)."""
    import os
    import sys
    import threading

    def fire():
        try:
            sys.stderr.write(f"{name}: warning: middleware teardown did not finish within "
                             f"{timeout_s:g} s; exiting with code {rc}\n")
            sys.stderr.flush()
            sys.stdout.flush()
        finally:
            os._exit(rc)

    timer = threading.Timer(timeout_s, fire)
    timer.daemon = True
    timer.start()
    return timer


class Shutdown:
    """SIGTERM / SIGINT -> a flag the main loops poll (clean shutdown, then exit 0)."""

    def __init__(self) -> None:
        self.requested = False
        signal.signal(signal.SIGTERM, self._handler)
        signal.signal(signal.SIGINT, self._handler)

    def _handler(self, signum, frame) -> None:  # noqa: ARG002
        self.requested = True


def declare(node, name: str, default):
    """Declare a dynamically typed parameter (the config dataclass validates the value)."""
    from rcl_interfaces.msg import ParameterDescriptor
    node.declare_parameter(name, default, ParameterDescriptor(dynamic_typing=True))
    return node.get_parameter(name).value


def check_no_unknown(node, allowed) -> None:
    """Refuse parameters given for this node that it does not declare (one line)."""
    given = set(getattr(node, "_parameter_overrides", {}) or {})
    unknown = sorted(k for k in given - set(allowed) - {"use_sim_time"}
                     if not k.startswith("qos_overrides"))
    if unknown:
        raise NodeConfigError(f"unknown parameter(s) {', '.join(unknown)} "
                             f"(allowed: {', '.join(sorted(allowed))})")


def _params_file_error(path: str) -> str | None:
    """One line if ``path`` is not a ROS 2 parameter file (YAML mapping of node names to
    ``ros__parameters`` mappings), else None."""
    import yaml
    try:
        with open(path, encoding="utf-8") as fh:
            doc = yaml.safe_load(fh)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        return f"not valid YAML{where} ({getattr(exc, 'problem', None) or type(exc).__name__})"
    except (OSError, UnicodeDecodeError) as exc:
        return f"cannot be read ({type(exc).__name__})"
    if not isinstance(doc, dict):
        return "expected a mapping of node names to {ros__parameters: {...}}"
    for node, body in doc.items():
        if not isinstance(body, dict) or not isinstance(body.get("ros__parameters", {}), dict):
            return f"{node!r}: expected a mapping with a 'ros__parameters' mapping"
    return None


def run_node(make_node, name: str, loop=None, argv=None) -> int:
    """Jazzy main(): init, build the node (config errors: one line, exit 2), spin a
    SingleThreadedExecutor until SIGTERM/SIGINT or ``node.done``, always shut down."""
    import os
    import sys

    import rclpy
    from rclpy.exceptions import ParameterException
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    from rclpy.signals import SignalHandlerOptions

    args = list(argv if argv is not None else sys.argv)
    for i, a in enumerate(args[:-1]):
        if a != "--params-file":
            continue
        if not os.access(args[i + 1], os.R_OK):
            print(f"{name}: error: --params-file {args[i + 1]}: not a readable file",
                  file=sys.stderr)
            return 2
        bad = _params_file_error(args[i + 1])
        if bad:                 # before rcl parses it (rcl would add its own ERROR line)
            print(f"{name}: error: --params-file {args[i + 1]}: {bad}", file=sys.stderr)
            return 2
    try:
        rclpy.init(args=args,
                   signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # noqa: BLE001 - e.g. an unreadable --params-file: one line
        text = str(exc).replace("\n", " ")
        print(f"{name}: error: {text[:300]}", file=sys.stderr)
        return 2
    stop = Shutdown()
    node = None
    executor = SingleThreadedExecutor()
    rc = 1              # (the exit code should the teardown hang: 1 while an error unwinds)
    try:
        try:
            node = make_node()
        except (ParameterException, ValueError) as exc:   # config errors are ValueErrors
            print(f"{name}: error: {str(exc).splitlines()[0] if str(exc) else type(exc).__name__}",
                  file=sys.stderr)
            rc = 2
            return rc
        executor.add_node(node)
        timeout = getattr(node, "spin_timeout", None)   # free-running pacing
        while rclpy.ok() and not stop.requested and not getattr(node, "done", False):
            executor.spin_once(timeout_sec=0.05 if timeout is None else timeout())
            if loop is not None:
                loop(node)
        rc = int(getattr(node, "exit_code", 0))
        if rc:
            print(f"{name}: error: {getattr(node, 'exit_message', 'failed')}", file=sys.stderr)
    except (KeyboardInterrupt, ExternalShutdownException):
        rc = 0
    finally:
        if node is not None:
            closer = getattr(node, "close", None)
            if closer is not None:
                try:
                    closer()
                except Exception as exc:  # noqa: BLE001 - report and keep shutting down
                    print(f"{name}: error during close: {exc}", file=sys.stderr)
        # the node's work is done: the middleware teardown alone is left
        watchdog = exit_if_teardown_hangs(name, rc)
        if node is not None:
            executor.remove_node(node)
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
        watchdog.cancel()
    return rc
