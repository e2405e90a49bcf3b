"""python -m modbot.hardware.emulator --ids 1,2,3 --model AX-18A [--latency-ms 16] [--fault 2:silent]"""

import argparse
import sys

from modbot.errors import ModbotError
from modbot.hardware.emulator.serve import serve, settings_from_args
from modbot.hardware.emulator_options import add_emulator_arguments


def main() -> int:
    parser = argparse.ArgumentParser(
        prog="python -m modbot.hardware.emulator", description="Emulate a Dynamixel bus on a pseudo-terminal."
    )
    add_emulator_arguments(parser)
    args = parser.parse_args()
    try:
        return serve(settings_from_args(args))
    except ModbotError as exc:
        print(f"emulator: error: {exc}", file=sys.stderr)
        return exc.exit_code


sys.exit(main())
