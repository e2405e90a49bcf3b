"""Failures counted per servo, and what an ending says about torque.

With a rotating read-back a dead servo is read every few ticks, so failed *ticks* in a row
never reach a limit while the others answer. Each servo therefore has its own count of
failed reads in a row; a read it answers resets it.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

#: Failed reads in a row a servo (or the whole bus, in failed ticks) may have; one more ends
#: the play at once: the others ramp down, every torque that can be released is.
MAX_FAILED_READS = 3


class ServoFailures:
    """Failed reads in a row, per servo ID."""

    def __init__(self, ids: Sequence[int]) -> None:
        self._in_a_row = dict.fromkeys(ids, 0)

    def answered(self, ids: Iterable[int]) -> None:
        for servo_id in ids:
            self._in_a_row[servo_id] = 0

    def failed(self, servo_id: int) -> int:
        """Count a failed read of `servo_id`; returns its failures in a row."""
        self._in_a_row[servo_id] = self._in_a_row.get(servo_id, 0) + 1
        return self._in_a_row[servo_id]


def torque_words(held: Sequence[int]) -> str:
    """What a user must know about torque after an ending: which servos may still hold it."""
    if not held:
        return "no servo had torque on"
    many = len(held) > 1
    return (
        f"servo{'s' if many else ''} {', '.join(map(str, held))} may still hold torque "
        f"(torque-off not acknowledged): switch {'their' if many else 'its'} power off"
    )


def with_torque_words(message: str, held: Sequence[int]) -> str:
    """`message` with what a user must know about torque: servos that may still hold it come
    first (a line the command line cuts short keeps them), "no servo had torque on" last."""
    return f"{torque_words(held)}: {message}" if held else f"{message}; {torque_words(held)}"
