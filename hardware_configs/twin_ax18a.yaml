# The bench twin (`modbot emulator --robot ROBOT --latency-ms 1`, docs/twin.md): the config of
# a rehearsal's play and pose. `--port` gives the pty the twin printed.
port: /dev/pts/5
baudrate: 1000000        # the twin's bus (--baud, default 1 Mbps)
protocol: 1
model: AX-18A
control_rate_hz: 50
retries: 3
latency_ms: 1            # the twin's adapter latency (--latency-ms 1)
reply_timeout_ms: 150    # the twin is a process on this computer: a busy one answers late
# no speed_limit or torque_limit: the servos keep their factory registers, the search's servo
# (a calibration needs both: use emerge_ax18a_u2d2.yaml for `modbot calibrate`)
servos:
  - {id: 1}              # every other ID: inverted false, offset 0 (the robot file's own)
