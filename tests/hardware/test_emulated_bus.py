"""DynamixelBus against the emulator on a pty: the real dynamixel_sdk + pyserial path.

Every client here talks to the emulator in lock step (see PtyEmulator.serial_factory), so
whether a servo answers never depends on how soon the emulator thread gets the CPU.
"""

import threading
import time

import numpy as np
import pytest

from helpers.hardware import fake_pacer
from modbot.hardware.bus import ServoBus
from modbot.hardware.control_tables import AX_12A, AX_18A
from modbot.hardware.dynamixel.link import DynamixelLink
from modbot.hardware.dynamixel.servo_tools import scan, set_id
from modbot.hardware.emulator import EmulatedBus, EmulatedServo, PtyEmulator, Reply
from modbot.hardware.errors import BusMismatchError, CommError, ServoFaultError


def test_servo_bus_is_abstract() -> None:
    with pytest.raises(TypeError):
        ServoBus([])  # type: ignore[abstract]
    # write_goals (the one clamp) and verify are written once in the base, over two hooks
    assert {
        "open",
        "close",
        "_probe",
        "set_torque",
        "_send_goals",
        "read_state",
        "advance",
    } <= ServoBus.__abstractmethods__
    assert not {"write_goals", "verify"} & ServoBus.__abstractmethods__


@pytest.mark.parametrize("model", ["AX-18A", "XL430-W250"])
def test_sync_write_readback_and_torque_release(model, pty_bus, fake_clock) -> None:
    emulated = EmulatedBus.with_ids([1, 2, 3], model, clock=fake_clock)  # servos move in robot time
    with PtyEmulator(emulated) as emu:
        bus = pty_bus(emu, [3, 1, 2], model, pacer=fake_pacer(fake_clock))  # joint order != ID order
        goals = np.array([0.4, -0.6, 5.0])
        with bus:
            assert bus.verify().ok
            bus.enable_torque()
            assert all(emulated.torque_states().values())
            sent = bus.write_goals(goals)
            assert np.allclose(sent, [0.4, -0.6, 1.57])
            # the goal ticks landed on the right servos (SYNC_WRITE has no reply: let the
            # emulator finish reading it)
            expected_ticks = bus.converter.to_ticks(goals)
            emu.settle()
            assert [emulated.servo(i).get("goal_position") for i in (3, 1, 2)] == list(expected_ticks)
            for _ in range(25):  # 0.5 s: enough for 1.6 rad at the servo's speed
                bus.advance(0.02)
            state = bus.read_state()
            assert np.allclose(state.position, sent, atol=0.01)
            assert np.allclose(state.voltage, 12.0) and np.allclose(state.temperature, 32)
        assert not any(emulated.torque_states().values())  # released on leaving
        assert all(s.torque_log[-1][1] is False for s in emulated.servos)


def test_torque_released_after_an_exception(ax_pty, pty_bus) -> None:
    bus = pty_bus(ax_pty, [1, 2, 3])
    with pytest.raises(RuntimeError, match="boom"), bus:
        bus.enable_torque()
        bus.write_goals(np.zeros(3))
        raise RuntimeError("boom")
    assert ax_pty.bus.torque_states() == {1: False, 2: False, 3: False}


def test_missing_and_wrong_model_are_reported_together(pty_bus) -> None:
    emulated = EmulatedBus([EmulatedServo(1, AX_18A), EmulatedServo(2, AX_12A)])
    with PtyEmulator(emulated) as emu:
        bus = pty_bus(emu, [1, 2, 4, 5])
        # the mismatch, not the failed release of absent servos, surfaces
        with pytest.raises(BusMismatchError) as info, bus:
            bus.verify()
    report = info.value.report
    assert report.missing == (4, 5)
    assert [(m.servo_id, m.found) for m in report.wrong_model] == [(2, "AX-12A")]
    msg = str(info.value)
    assert "missing ID 4, 5" in msg and "ID 2 is AX-12A, expected AX-18A" in msg
    assert "\n" not in msg


class LateEmulatedBus(EmulatedBus):
    """The emulator thread of a loaded machine that does not get the CPU in time: answers
    only once `gate` is set, and then at least `delay` s after each instruction arrived."""

    gate: threading.Event | None = None
    delay = 0.05

    def respond(self, data: bytes, now: float, host_baud: float | None = None) -> list[Reply]:
        if self.gate is not None:
            assert self.gate.wait(60)
        time.sleep(self.delay)  # a lower bound on lateness, nothing waits for it to pass
        return super().respond(data, now, host_baud)


def test_a_late_emulator_thread_cannot_make_a_present_servo_missing(pty_bus) -> None:
    """The cause of the old flake: the link waits 2 x 3 + 2 ms for a reply, three tries, so
    by port name a present servo is "missing" whenever the emulator thread answers later."""
    held = LateEmulatedBus.with_ids([1], "AX-18A")
    held.gate = threading.Event()
    with PtyEmulator(held) as emu:
        by_name = DynamixelLink(emu.port, latency_ms=3.0)
        by_name.open()
        try:
            assert by_name.ping(1) is None  # no reply can come before the gate opens
        finally:
            held.gate.set()
            by_name.close()
    with PtyEmulator(LateEmulatedBus.with_ids([1, 2], "AX-18A")) as emu:
        bus = pty_bus(emu, [1, 2])  # lock step: reads wait for the emulator, however late
        with bus:
            assert bus.verify().ok


def test_corrupted_replies_are_retried_then_reported(ax_pty, pty_bus) -> None:
    bus = pty_bus(ax_pty, [1, 2, 3], retries=3)
    with bus:
        ax_pty.bus.servo(2).faults.corrupt = 2  # two bad replies, the third try succeeds
        assert bus.read_state().position.shape == (3,)
        ax_pty.bus.servo(2).faults.corrupt = -1
        with pytest.raises(CommError) as info:
            bus.read_state()
        ax_pty.bus.servo(2).faults.corrupt = 0
    msg = str(info.value)
    assert ax_pty.port in msg and "ID 2" in msg and "present_position" in msg
    assert "3 tries" in msg and "corrupted reply" in msg


def test_silent_and_truncated_servos_are_comm_errors(ax_pty, pty_bus) -> None:
    bus = pty_bus(ax_pty, [1, 2, 3], retries=2)
    with bus:
        ax_pty.bus.servo(3).faults.silent = -1
        with pytest.raises(CommError, match=r"ID 3 .* 2 tries \(no reply\)"):
            bus.read_state()
        ax_pty.bus.servo(3).faults.silent = 0
        ax_pty.bus.servo(1).faults.drop_bytes, ax_pty.bus.servo(1).faults.drop_count = 3, -1
        with pytest.raises(CommError, match=r"ID 1 .*\((corrupted reply|no reply)\)"):
            bus.read_state()
        ax_pty.bus.servo(1).faults.drop_count = 0


@pytest.mark.parametrize(
    "model,bits,words",
    [
        ("AX-18A", 0x20, "overload"),
        ("AX-18A", 0x05, "input voltage error, overheating"),
        ("XL430-W250", 0x04, "overheating"),
        ("XL430-W250", 0x21, "input voltage error, overload"),
    ],
)
def test_error_bits_become_servo_faults(model, bits, words, pty_bus) -> None:
    emulated = EmulatedBus.with_ids([1, 2], model)
    with PtyEmulator(emulated) as emu:
        bus = pty_bus(emu, [1, 2], model)
        with bus:
            bus.read_state()
            emulated.servo(2).faults.error_bits = bits
            with pytest.raises(ServoFaultError) as info:
                bus.read_state()
    assert info.value.servo_id == 2 and f"ID 2 reports {words}" in str(info.value)
    assert not isinstance(info.value, CommError)


def test_scan_and_set_id(ax_pty) -> None:
    link = DynamixelLink(ax_pty.port, latency_ms=3.0, serial_factory=ax_pty.serial_factory())
    link.open()
    try:
        found = scan(link, range(8))
        assert [(s.servo_id, s.model, s.voltage) for s in found] == [
            (1, "AX-18A", 12.0),
            (2, "AX-18A", 12.0),
            (3, "AX-18A", 12.0),
        ]
        assert set_id(link, 3, 7) == "AX-18A"
        assert [s.servo_id for s in scan(link, range(8))] == [1, 2, 7]
        with pytest.raises(Exception, match="ID 2 is already taken"):
            set_id(link, 1, 2)
        with pytest.raises(Exception, match=r"outside 0\.\.253"):
            set_id(link, 1, 254)
    finally:
        link.close()
    assert ax_pty.bus.servo(7).get("id") == 7


def test_protocol2_scan_uses_broadcast_ping(xl_pty) -> None:
    link = DynamixelLink(xl_pty.port, protocol=2, latency_ms=3.0, serial_factory=xl_pty.serial_factory())
    link.open()
    try:
        found = scan(link)  # all 254 IDs through one broadcast ping
    finally:
        link.close()
    assert [(s.servo_id, s.model_number) for s in found] == [(1, 1060), (2, 1060), (3, 1060)]


def test_speed_and_torque_limits_are_written_on_enable(ax_pty, pty_bus) -> None:
    bus = pty_bus(ax_pty, [1, 2, 3], speed_limit=2.0, torque_limit=0.5)
    with bus:
        bus.enable_torque()
        servo = ax_pty.bus.servo(1)
        assert servo.get("moving_speed") == round(2.0 * 60 / (2 * np.pi) / 0.111)
        assert servo.get("torque_limit") == round(0.5 * 1023)
