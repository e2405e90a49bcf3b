"""Argument types checked where they enter: the bench commands' numbers (play, servos,
pose) and the seeds, counts and budgets of the others.

Every type function refuses NaN, infinities and values out of its range with a short
reason, which the parser (modbot.cli.parsing.ModbotParser) reports as one `modbot: error:
...` line with exit code 2, like every other user error.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable

#: Longest play or hold a bench command accepts (s): an hour.
MAX_SECONDS = 3600.0
MAX_RATE_HZ = 10_000.0
MAX_SPEED_RAD_S = 100.0
MAX_ANGLE_RAD = 2 * math.pi
#: Largest seed: numpy takes any, but a robot file keeps its run's seed as a JSON-safe integer.
MAX_SEED = 2**32 - 1
#: Most worker processes a local pool or a LocalCluster is asked for.
MAX_WORKERS = 1024


def _shown(text: str, limit: int = 40) -> str:
    """The argument as a message quotes it: at most `limit` characters."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


def number(what: str, *, lo: float, hi: float, lo_open: bool = False, hi_open: bool = False) -> Callable[[str], float]:
    """A finite float in [lo, hi] (open ends where asked)."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{_shown(text)!r} is not a number ({what})") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"{_shown(text)} is not a finite number ({what})")
        low_ok = value > lo if lo_open else value >= lo
        high_ok = value < hi if hi_open else value <= hi
        if not (low_ok and high_ok):
            left, right = "(" if lo_open else "[", ")" if hi_open else "]"
            raise argparse.ArgumentTypeError(f"{_shown(text)} is outside {left}{lo:g}, {hi:g}{right} ({what})")
        return value

    return parse


def integer(what: str, *, lo: int, hi: int) -> Callable[[str], int]:
    """An integer in [lo, hi]."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{_shown(text)!r} is not a whole number ({what})") from None
        if not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"{_shown(text)} is outside {lo}..{hi} ({what})")
        return value

    return parse


duration = number("seconds", lo=0.0, hi=MAX_SECONDS, lo_open=True)
hold = number("seconds", lo=0.0, hi=MAX_SECONDS)
rate = number("Hz", lo=0.0, hi=MAX_RATE_HZ, lo_open=True)
speed = number("rad/s", lo=0.0, hi=MAX_SPEED_RAD_S, lo_open=True)
angle = number("rad", lo=-MAX_ANGLE_RAD, hi=MAX_ANGLE_RAD)
latency = number("ms", lo=0.0, hi=1000.0)
servo_id = integer("a servo ID", lo=0, hi=253)
seed = integer("a seed", lo=0, hi=MAX_SEED)


#: Heaviest load arm and longest arm a calibration takes (kg, m): a bench, not a crane.
MAX_LOAD_KG = 5.0
MAX_ARM_M = 1.0
#: Longest distance a bench measurement may be (m).
MAX_DISTANCE_M = 1000.0


def load(text: str) -> tuple[float, float]:
    """A load arm KG@M: (mass kg, arm m), both finite and positive."""
    mass_text, at, arm_text = text.partition("@")
    if not at:
        raise argparse.ArgumentTypeError(f"{_shown(text)!r} is not KG@M (a mass at a distance, e.g. 0.2@0.1)")
    mass = number("kg", lo=0.0, hi=MAX_LOAD_KG, lo_open=True)(mass_text)
    arm = number("m", lo=0.0, hi=MAX_ARM_M, lo_open=True)(arm_text)
    return mass, arm


def id_list(text: str) -> list[int]:
    """Servo IDs: `1`, `1,2,3` or `1-4` (each 0..253, none twice)."""
    ids: list[int] = []
    for part in text.split(","):
        first, dash, last = part.strip().partition("-")
        span = [servo_id(first)] if not dash else list(range(servo_id(first), servo_id(last) + 1))
        if not span:
            raise argparse.ArgumentTypeError(f"{part!r} is an empty range of IDs")
        ids += span
    if len(set(ids)) != len(ids):
        raise argparse.ArgumentTypeError(f"{_shown(text)!r} names a servo twice")
    return ids


def distances(text: str) -> list[float]:
    """Measured distances in m: `0.42` or `0.42,0.40,0.45` (each finite, >= 0)."""
    parse = number("m", lo=0.0, hi=MAX_DISTANCE_M)
    return [parse(part.strip()) for part in text.split(",")]


calibration_seconds = number("seconds", lo=6.0, hi=600.0)
fit_evaluations = integer("simulations", lo=1, hi=1000)
