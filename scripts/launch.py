"""Run one of dock_bringup's launch files the way `ros2 launch dock_bringup FILE` would.

For installs without the `launch` package (the PyPI wheels): reads the file with
dock_sim.launch_xml, starts every node in its own process (logs under --log-dir), and on
Ctrl-C stops them, consumers first. Usage: python scripts/launch.py sim.launch.xml
real_time_factor:=3.0 (arguments as name:=value, as ros2 launch takes them).
"""

from __future__ import annotations

import argparse
import os
import pathlib
import sys
import time
from xml.etree import ElementTree

from dock_sim.bringup import (BringupError, exit_on_signals, launch_file, start_launch,
                              stop_all)
from dock_sim.launch_xml import load_launch


def show_args(path: pathlib.Path, names: tuple[str, ...]) -> str:
    """The arguments as `ros2 launch --show-args` lists them: name, description, default."""
    declared = {e.get('name'): e for e in ElementTree.parse(path).getroot() if e.tag == 'arg'}
    lines = ["Arguments (pass arguments as '<name>:=<value>'):", '']
    for name in names:
        arg = declared[name]
        lines += [f"    '{name}':", f"        {arg.get('description', 'no description given')}"]
        default = arg.get('default')
        lines += [f"        (default: '{default}')" if default is not None else
                  '        (required)', '']
    return '\n'.join(lines).rstrip()


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('file', help='a launch file of dock_bringup, e.g. sim.launch.xml')
    parser.add_argument('arguments', nargs='*', metavar='name:=value',
                        help="the launch file's arguments (--show-args lists them)")
    parser.add_argument('--log-dir', type=pathlib.Path, default=pathlib.Path('results/launch'),
                        help='where each node logs (default: results/launch)')
    parser.add_argument('--show-args', action='store_true',
                        help="list the launch file's arguments and exit")
    args = parser.parse_args()
    exit_on_signals()
    try:
        given = dict(a.split(':=', 1) for a in args.arguments)
    except ValueError:
        parser.error(f'arguments are name:=value, got {args.arguments}')
    try:
        path = launch_file(args.file)
        if args.show_args:
            print(show_args(path, load_launch(path, given).arguments))
            return 0
        processes, skipped = start_launch(path, given, dict(os.environ), args.log_dir)
    except BringupError as exc:
        print(f'launch: {exc}', file=sys.stderr)
        return 2
    for name in skipped:
        print(f'launch: skipped {name}: its package is not installed here', flush=True)
    print(f'launch: {len(processes)} nodes running ({", ".join(p.name for p in processes)}); '
          f'logs in {args.log_dir}/; Ctrl-C stops them', flush=True)
    try:
        while all(p.poll() is None for p in processes):
            time.sleep(0.2)
        print(f'launch: {[p.name for p in processes if p.poll() is not None]} exited; see '
              f'{args.log_dir}/', file=sys.stderr)
    except KeyboardInterrupt:
        pass
    finally:
        stop_all(processes)
    return 0


if __name__ == '__main__':
    sys.exit(main())
