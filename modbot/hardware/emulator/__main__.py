"""python -m modbot.hardware.emulator --ids 1,2,3 --model AX-18A"""

import argparse
import sys

from modbot.errors import ModbotError
from modbot.hardware.emulator.serve import parse_ids, serve


def main() -> int:
    parser = argparse.ArgumentParser(
        prog="python -m modbot.hardware.emulator", description="Emulate a Dynamixel bus on a pseudo-terminal."
    )
    parser.add_argument("--ids", default="1", help="servo IDs, e.g. 1,2,3 or 1-10")
    parser.add_argument("--model", default="AX-18A", help="AX-12A, AX-18A, XL430-W250, XM430-W350")
    args = parser.parse_args()
    try:
        return serve(parse_ids(args.ids), args.model)
    except ModbotError as exc:
        print(f"emulator: error: {exc}", file=sys.stderr)
        return exc.exit_code


sys.exit(main())
