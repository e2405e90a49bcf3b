"""What a bench run measured on one servo: goals sent and angles read, each at its time.

Built from the PlaybackLog of the excitation (only the ticks whose read-back succeeded),
kept as JSON next to the servo profile (`<profile>.data.json`) so a fit can be checked or
redone later, and never unpickled.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from modbot.errors import ModbotError
from modbot.hardware.playback.loop import PlaybackLog
from modbot.simulation.servo_bench import Load
from modbot.userfiles import parse_json, read_user_file, write_output

DATA_FORMAT = "modbot-calibration-data"


@dataclass(frozen=True)
class BenchRecord:
    """One servo's excitation: goals (rad, joint frame) at `send_times`, measured angles at
    `sample_times` (s since the excitation started), and the load arm it carried."""

    servo_id: int
    model: str
    send_times: np.ndarray
    goals: np.ndarray
    sample_times: np.ndarray
    measured: np.ndarray
    load: Load | None = None

    @classmethod
    def from_log(cls, log: PlaybackLog, servo_id: int, model: str, load: Load | None = None) -> BenchRecord:
        """The record of joint 0 of a one-servo play."""
        sent = log.sent if log.sent is not None else log.times
        when = log.sampled[:, 0] if log.sampled is not None else log.times
        measured = log.measured[:, 0]
        ok = np.isfinite(measured) & np.isfinite(when)
        if log.failed is not None:
            ok &= ~log.failed
        return cls(servo_id, model, sent.copy(), log.commanded[:, 0].copy(), when[ok].copy(), measured[ok].copy(), load)

    def to_dict(self) -> dict[str, Any]:
        return {
            "id": self.servo_id,
            "model": self.model,
            "load": None if self.load is None else {"mass": self.load.mass, "arm": self.load.arm},
            "send_times": self.send_times.tolist(),
            "goals": self.goals.tolist(),
            "sample_times": self.sample_times.tolist(),
            "measured": self.measured.tolist(),
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> BenchRecord:
        load = data.get("load")
        return cls(
            int(data["id"]),
            str(data["model"]),
            np.asarray(data["send_times"], dtype=float),
            np.asarray(data["goals"], dtype=float),
            np.asarray(data["sample_times"], dtype=float),
            np.asarray(data["measured"], dtype=float),
            None if load is None else Load(float(load["mass"]), float(load["arm"])),
        )


#: Largest calibration data file read back (the samples of a few servos' ten-minute benches).
DATA_MAX_BYTES = 64 << 20


def data_path(profile: Path) -> Path:
    """Where the recorded data of a profile goes: next to it, `<name>.data.json`."""
    return profile.with_name(profile.stem + ".data.json")


def save_records(records: Sequence[BenchRecord], path: Path) -> Path:
    """Write the records as JSON (one file for every servo of a calibration)."""
    doc = {"format": DATA_FORMAT, "version": 1, "servos": [r.to_dict() for r in records]}
    return write_output(path, json.dumps(doc, separators=(",", ":")) + "\n", "calibration data", ModbotError)


def load_records(path: Path) -> list[BenchRecord]:
    """The records of a calibration data file."""
    doc = parse_json(
        read_user_file(path, "calibration data file", ModbotError, max_bytes=DATA_MAX_BYTES), str(path), ModbotError
    )
    try:
        if doc.get("format") != DATA_FORMAT:
            raise ValueError("not a calibration data file")
        return [BenchRecord.from_dict(d) for d in doc["servos"]]
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise ModbotError(f"{path}: cannot read calibration data ({exc})") from None
