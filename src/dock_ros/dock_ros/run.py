"""A node's `main()`: refuse a bad configuration in one line, stop the robot before exiting.

rclpy's own signal handler shuts the context down as soon as Ctrl-C or SIGTERM arrives, before
a `finally` can publish anything, so a node that commanded motion could not send its stop.
`run_node` installs its own handlers instead: a signal only asks the spin loop to end (raising
from the handler could land inside rclpy's C++ calls and surface as a RuntimeError), the loop
ends within one 0.1 s wait, the node's `on_exit()` runs while the context is still valid (a zero
`cmd_vel`, flushed), then the node is destroyed and the context shut down. The same happens when
a callback raises (the exception propagates: exit code 1) and on an external shutdown request.
"""

from __future__ import annotations

import signal
import sys
import threading
from typing import Callable, Sequence

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from dock_ros.params import ParamError

__all__ = ['run_node']


def run_node(factory: Callable[[], Node], args: Sequence[str] | None = None, *,
             name: str, refusals: tuple[type[BaseException], ...] = ()) -> None:
    """Create the node with factory() and spin it until a signal, an error or a shutdown.

    `name` is the logger's for a node that could not be created; `refusals` are the
    exception types (besides ParamError) that mean "bad configuration": each gives one FATAL
    line `cannot start: ...` and exit code 2.
    """
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()

    def request_stop(signum: int, frame: object) -> None:
        stop.set()

    signal.signal(signal.SIGINT, request_stop)
    signal.signal(signal.SIGTERM, request_stop)
    try:
        node = factory()
    except (ParamError, *refusals) as exc:
        rclpy.logging.get_logger(name).fatal(f'cannot start: {exc}')
        rclpy.try_shutdown()
        sys.exit(2)
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    try:
        while not stop.is_set() and rclpy.ok(context=node.context):
            executor.spin_once(timeout_sec=0.1)
    except ExternalShutdownException:
        pass
    finally:
        on_exit = getattr(node, 'on_exit', None)
        if on_exit is not None:
            on_exit()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
