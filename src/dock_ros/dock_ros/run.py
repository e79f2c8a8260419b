"""A node's `main()`: refuse a bad configuration in one line, stop the robot before exiting.

rclpy's own signal handler shuts the context down as soon as Ctrl-C or SIGTERM arrives, before
a `finally` can publish anything, so a node that commanded motion could not send its stop.
`run_node` installs its own handlers instead: the signal ends the spin, the node's `on_exit()`
runs while the context is still valid (a zero `cmd_vel`, flushed), then the node is destroyed
and the context shut down. The same happens when a callback raises (the exception is logged
and the exit code is 1) and on an external shutdown request.
"""

from __future__ import annotations

import signal
import sys
from typing import Callable, Sequence

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from dock_ros.params import ParamError

__all__ = ['run_node']


def _raise_interrupt(signum: int, frame: object) -> None:
    # Later signals are ignored: on_exit() must be allowed to finish its stop.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    raise KeyboardInterrupt


def run_node(factory: Callable[[], Node], args: Sequence[str] | None = None, *,
             name: str, refusals: tuple[type[BaseException], ...] = ()) -> None:
    """Create the node with factory() and spin it until a signal, an error or a shutdown.

    `name` is the logger's for a node that could not be created; `refusals` are the
    exception types (besides ParamError) that mean "bad configuration": each gives one FATAL
    line `cannot start: ...` and exit code 2.
    """
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGINT, _raise_interrupt)
    signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        node = factory()
    except (ParamError, *refusals) as exc:
        rclpy.logging.get_logger(name).fatal(f'cannot start: {exc}')
        rclpy.try_shutdown()
        sys.exit(2)
    except KeyboardInterrupt:
        rclpy.try_shutdown()
        return
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        on_exit = getattr(node, 'on_exit', None)
        if on_exit is not None:
            on_exit()
        node.destroy_node()
        rclpy.try_shutdown()
