# EMeRGE-style modules: Dynamixel AX-18A servos (protocol 1.0) on a U2D2 / USB2Dynamixel.
# Servo list order is the robot's joint order (the order of the genome's joints).
port: /dev/ttyUSB0
baudrate: 1000000        # AX factory default is 1 Mbps (baud register 1)
protocol: 1
model: AX-18A
control_rate_hz: 50
speed_limit: 6.0         # rad/s written to Moving Speed when torque comes on (no-load ~10)
torque_limit: 0.8        # fraction of max torque (Torque Limit register, 0..1023)
retries: 3               # tries per transfer before a communication error
latency_ms: 16           # the U2D2's FTDI latency timer (factory 16 ms); after
                         #   echo 1 | sudo tee /sys/bus/usb-serial/devices/ttyUSB0/latency_timer
                         # say 1 here: the bus budget then allows 50 Hz with every servo read back
return_delay_us: 500     # the servos' Return Delay Time, written at set-up (factory 500; 0 is faster)
limits:                  # stop a play (ramp down, release torque); the datasheet defaults:
  max_temperature_c: 70  # 5 °C below the AX-18A's own Temperature Limit (75): read, or estimated from load
  min_voltage_v: 9.0     # the AX-18A's input range is 9.0-12.0 V: stop once a servo averages under it
  sag_window_s: 1.0      #   over 1 s (a stance's dip is no harm); one read under its own 6 V alarm stops at once
  max_voltage_v: 12.6
  thermal:               # how an AX-18A heats under load (modbot/hardware/thermal.py, docs/hardware.md):
    rise_c: 225          #   steady rise at stall: 12 V x 2.2 A (e-Manual) x 8.5 K/W (its 32x50x40 mm case)
    time_s: 480          #   8.5 K/W x 56 J/K (its 55.9 g at ~1 J/(g K)): a stalled servo trips in ~1.5 min
joint_limits: [-1.57, 1.57]
servos:
  - {id: 1, inverted: false, offset: 0.0}
  - {id: 2, inverted: false, offset: 0.0}
  - {id: 3, inverted: true, offset: 0.0}
  - {id: 4, inverted: false, offset: 0.0}
