"""Run a long playback on an emulated port (used by the SIGINT/SIGTERM tests as a subprocess).

argv: PORT LATENCY_MS. Prints PLAYING once ten ticks have been played, so the test signals
a process that is known to be inside the playback loop with torque on.
"""

import faulthandler
import signal
import sys

import numpy as np

from modbot.control.wave import WaveController
from modbot.hardware.channels import ServoChannel
from modbot.hardware.control_tables import AX_18A
from modbot.hardware.dynamixel.bus import BusSettings, DynamixelBus
from modbot.hardware.playback.loop import PlayOptions, play

faulthandler.register(signal.SIGUSR1)  # the test asks where a hung player is
# Ctrl-C raises KeyboardInterrupt, as in a terminal, whatever this process inherited: a
# test run started in the background by a non-interactive shell ignores SIGINT, and so
# would every process it starts.
signal.signal(signal.SIGINT, signal.default_int_handler)
port, latency_ms = sys.argv[1], float(sys.argv[2])
bus = DynamixelBus(port, [ServoChannel(i, AX_18A) for i in (1, 2, 3)], BusSettings(latency_ms=latency_ms))
controller = WaveController(np.array([[0.5, 1.0, 0.0, 0.0]] * 3))
played = []


def on_tick(t, commanded, state):
    played.append(t)
    if len(played) == 10:
        print("PLAYING", flush=True)


with bus:
    play(bus, controller, PlayOptions(duration=60.0, control_rate_hz=50, ramp_speed=5.0, on_tick=on_tick))
