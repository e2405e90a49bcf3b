"""`modbot servos scan | set-id | move`: prepare and check real Dynamixel modules."""

from __future__ import annotations

import argparse
import math
from typing import TYPE_CHECKING

from modbot.errors import ModbotError

if TYPE_CHECKING:  # the serial stack loads when a bus is opened, not for --help
    from modbot.hardware.dynamixel_link import DynamixelLink


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = subparsers.add_parser(
        "servos",
        help="scan a servo bus, change IDs, bench-move",
        description="Prepare and check real Dynamixel servos on a serial bus (a U2D2 / USB2Dynamixel "
        "adapter, or the path `modbot emulator` prints).",
    )
    sub = parser.add_subparsers(dest="servos_command", metavar="ACTION")
    sub.required = True

    def common(p: argparse.ArgumentParser) -> None:
        p.add_argument("--port", required=True, help="serial port, e.g. /dev/ttyUSB0")
        p.add_argument(
            "--protocol", type=int, choices=(1, 2), default=1, help="1 for AX-12A/AX-18A (default), 2 for XL430/XM430"
        )
        p.add_argument("--baud", type=int, default=1_000_000, help="baud rate (default 1000000)")
        p.add_argument(
            "--latency-ms", type=float, default=16.0, help="adapter latency used in reply timeouts (default 16)"
        )

    p = sub.add_parser("scan", help="list every servo on the bus")
    common(p)
    p.add_argument("--ids", default="0-253", help="IDs to probe (default 0-253)")
    p.set_defaults(func=_scan)

    p = sub.add_parser("set-id", help="change a servo's ID (new servos ship with ID 1)")
    common(p)
    p.add_argument("old", type=int, metavar="OLD", help="the servo's present ID (a new servo has ID 1)")
    p.add_argument("new", type=int, metavar="NEW", help="the ID to give it, 0..253")
    p.set_defaults(func=_set_id)

    p = sub.add_parser("move", help="move one servo to an angle, then release torque")
    common(p)
    p.add_argument("--id", type=int, required=True, dest="servo_id", help="ID of the servo to move")
    p.add_argument("--angle", type=float, required=True, help="rad, clamped to [-1.57, 1.57]")
    p.add_argument("--hold", type=float, default=1.0, help="seconds to wait (default 1)")
    p.set_defaults(func=_move)


def _link(args: argparse.Namespace) -> DynamixelLink:
    from modbot.hardware.dynamixel_link import SUPPORTED_BAUDRATES, DynamixelLink

    if args.baud not in SUPPORTED_BAUDRATES:
        raise ModbotError(f"baud rate {args.baud} is not supported (e.g. 57600, 1000000)")
    link = DynamixelLink(args.port, protocol=args.protocol, baudrate=args.baud, latency_ms=args.latency_ms)
    link.open()
    return link


def _scan(args: argparse.Namespace) -> int:
    from modbot.hardware.emulator.serve import parse_ids
    from modbot.hardware.servo_tools import scan

    ids = parse_ids(args.ids)
    link = _link(args)
    try:
        found = scan(link, ids)
    finally:
        link.close()
    if not found:
        print(f"no servos answered on {args.port} (protocol {args.protocol}.0, {args.baud} baud)")
        return 1
    print(f"{'ID':>3}  {'model':<12} {'firmware':>8} {'position':>8} {'rad':>7} {'voltage':>7}")
    for s in found:
        rad = "" if math.isnan(s.position_rad) else f"{s.position_rad:+.3f}"
        volt = "" if math.isnan(s.voltage) else f"{s.voltage:.1f} V"
        print(f"{s.servo_id:>3}  {s.model:<12} {s.firmware:>8} {s.position_ticks:>8} {rad:>7} {volt:>7}")
    return 0


def _set_id(args: argparse.Namespace) -> int:
    from modbot.hardware.servo_tools import set_id

    link = _link(args)
    try:
        model = set_id(link, args.old, args.new)
    finally:
        link.close()
    print(f"{model} ID {args.old} -> {args.new}")
    return 0


def _move(args: argparse.Namespace) -> int:
    from modbot.hardware.servo_tools import move

    link = _link(args)
    try:
        commanded, reached = move(link, args.servo_id, args.angle, args.hold)
    finally:
        link.close()
    note = "" if commanded == args.angle else f" (clamped from {args.angle:+.3f})"
    print(f"ID {args.servo_id}: commanded {commanded:+.3f} rad{note}, reached {reached:+.3f} rad; torque released")
    return 0
