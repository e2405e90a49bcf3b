"""Bus budget vs reality: predicted and achieved control rate, period p99 and gait duration.

For AX-18A (protocol 1.0, one READ per servo) and XL430-W250 (2.0, one SYNC_READ), 4 and 12
servos, an adapter latency of 1 ms and 16 ms: the emulator runs in its own process
(`python -m modbot.hardware.emulator --latency-ms L`), in real time, on a pty, so the bus is
a real port between two programs as with a U2D2. Each case plays the same 50 Hz gait twice
with the shared playback loop:

- planned: at the rate and read-back the bus budget plans (what `modbot play` does);
- forced: every servo read every tick at 50 Hz, whatever the bus can carry (the loop must
  then sample the gait coarsely, but keep its timing).

"duration error" is the gait's wall-clock duration against the commanded one (the old
tick-counted loop played 3 AX servos at 16 ms +150 % long).

    python benchmarks/control_loop.py [--seconds 4]
"""

from __future__ import annotations

import argparse
import subprocess
import sys

import numpy as np

from modbot.control.wave import WaveController
from modbot.hardware.channels import ServoChannel
from modbot.hardware.control_tables import get_model
from modbot.hardware.dynamixel.bus import BusSettings, DynamixelBus
from modbot.hardware.playback.budget import bus_budget, plan_rate
from modbot.hardware.playback.loop import PlayOptions, play

REQUESTED_HZ = 50.0
CASES = [(m, n, lat) for m in ("AX-18A", "XL430-W250") for n in (4, 12) for lat in (1.0, 16.0)]


def _case(model: str, n: int, latency_ms: float, seconds: float) -> dict[str, float]:
    spec = get_model(model)
    command = [sys.executable, "-m", "modbot.hardware.emulator", "--ids", f"1-{n}", "--model", model]
    emulator = subprocess.Popen(
        [*command, "--latency-ms", str(latency_ms)],
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    try:
        assert emulator.stdout is not None
        port = emulator.stdout.readline().strip()
        budget = bus_budget(protocol=spec.protocol, baudrate=1_000_000, n_servos=n, latency_s=latency_ms / 1e3)
        plan = plan_rate(budget, REQUESTED_HZ)
        # the reply window leaves room for the emulator process being scheduled late
        bus = DynamixelBus(
            port,
            [ServoChannel(i, spec) for i in range(1, n + 1)],
            BusSettings(latency_ms=latency_ms, reply_timeout_ms=2 * latency_ms + 40.0),
        )
        controller = WaveController(np.array([[0.4, 2.0, 0.3 * k, 0.0] for k in range(n)]))
        out: dict[str, float] = {"predicted": plan.rate_hz, "reads": plan.reads_per_tick}
        with bus:
            for mode, rate, reads in (("planned", plan.rate_hz, plan.reads_per_tick), ("forced", REQUESTED_HZ, n)):
                log = play(
                    bus,
                    controller,
                    PlayOptions(duration=seconds, control_rate_hz=rate, reads_per_tick=reads, ramp_speed=50.0),
                )
                assert log.rate is not None
                out[f"{mode}_hz"] = log.rate.achieved_hz
                out[f"{mode}_p99"] = log.rate.p99_ms
                out[f"{mode}_error"] = 100.0 * (log.rate.duration_s - seconds) / seconds
        return out
    finally:
        emulator.terminate()
        emulator.wait(timeout=5)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=4.0, help="gait duration of each play (default 4)")
    args = parser.parse_args()
    head = (
        "| model | servos | latency | predicted | reads/tick | achieved | p99 period | duration error "
        "| forced: achieved | p99 | duration error |"
    )
    print(head)
    print("| --- " * 11 + "|")
    for model, n, latency in CASES:
        r = _case(model, n, latency, args.seconds)
        proto = "1.0" if get_model(model).protocol == 1 else "2.0"
        print(
            f"| {model} ({proto}) | {n} | {latency:g} ms | {r['predicted']:.1f} Hz | {int(r['reads'])} "
            f"| {r['planned_hz']:.1f} Hz | {r['planned_p99']:.1f} ms | {r['planned_error']:+.1f} % "
            f"| {r['forced_hz']:.1f} Hz | {r['forced_p99']:.1f} ms | {r['forced_error']:+.1f} % |",
            flush=True,
        )


if __name__ == "__main__":
    main()
