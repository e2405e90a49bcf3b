"""What checking a bus against the expected robot found, in a module of its own.

Both the bus (which builds the report) and the errors (BusMismatchError carries it) need the
record; keeping it below both is what keeps bus, channels and errors free of an import cycle.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field


@dataclass(frozen=True)
class ServoMismatch:
    """One expected servo that is present with the wrong model."""

    servo_id: int
    expected: str
    found: str


@dataclass(frozen=True)
class VerifyReport:
    """What :meth:`ServoBus.verify` found: every missing ID and every wrong model at once."""

    expected: Mapping[int, str]
    found: Mapping[int, str] = field(default_factory=dict)
    missing: tuple[int, ...] = ()
    wrong_model: tuple[ServoMismatch, ...] = ()

    @property
    def ok(self) -> bool:
        """True when every expected servo answered with the expected model."""
        return not self.missing and not self.wrong_model

    def summary(self) -> str:
        """One line naming every problem, or 'all N servos present'."""
        if self.ok:
            return f"all {len(self.expected)} servos present ({', '.join(map(str, self.expected))})"
        parts = []
        if self.missing:
            parts.append("missing ID " + ", ".join(str(i) for i in self.missing))
        if self.wrong_model:
            parts.append(
                "wrong model: "
                + "; ".join(f"ID {m.servo_id} is {m.found}, expected {m.expected}" for m in self.wrong_model)
            )
        return "; ".join(parts)
