# Geometry and physics of the EMeRGE-style modules, in SI units (m, kg, s, rad, N·m).
# Read by modbot.genome.library; every number the simulator uses about a module lives here.
#
# Frames: a module's own frame has its origin at the module's centre. `parent_face`
# is where its parent's socket touches it and `inward` the direction from that face
# into the module; a child is placed so that its inward axis is its parent socket's
# normal, then turned about that axis by orientation x 90 degrees.
# Sources: gym-rem assets (rect.urdf, servo.py, Servo.urdf) and the AX-18A datasheet.
version: 1

ground:
  friction: [0.9, 0.005, 0.0001]   # sliding, torsional, rolling (gym-rem plane: 0.9)

placement:
  spawn_clearance: 0.002     # root's lower face starts this high above the ground (gym-rem)
  overlap_tolerance: 0.001   # boxes sharing less than this along an axis only touch
  collision_inset: 0.0005    # collision boxes are this much smaller on every face, so
                             # modules that merely touch do not rub against each other

modules:
  rect:
    movable: false
    size: [0.061, 0.061, 0.061]
    mass: 0.100
    friction: [0.9, 0.005, 0.0001]
    rgba: [0.23, 0.32, 0.55, 1.0]
    parent_face: {position: [0.0, 0.0, -0.0305], inward: [0, 0, 1]}
    sockets:                     # order = order in which children are realised
      "+x": {position: [0.0305, 0.0, 0.0], normal: [1, 0, 0]}
      "+y": {position: [0.0, 0.0305, 0.0], normal: [0, 1, 0]}
      "-x": {position: [-0.0305, 0.0, 0.0], normal: [-1, 0, 0]}
      "-y": {position: [0.0, -0.0305, 0.0], normal: [0, -1, 0]}
      "+z": {position: [0.0, 0.0, 0.0305], normal: [0, 0, 1]}

  servo:
    movable: true
    size: [0.103, 0.061, 0.061]  # length along x, square section
    friction: [0.9, 0.005, 0.0001]
    rgba: [0.13, 0.57, 0.55, 1.0]
    moving_rgba: [0.99, 0.90, 0.15, 1.0]
    parent_face: {position: [-0.0515, 0.0, 0.0], inward: [1, 0, 0]}
    # The horn joins two halves at the module's centre and turns about z.
    halves:
      fixed: {x_range: [-0.0515, 0.0], mass: 0.0825}
      moving: {x_range: [0.0, 0.0515], mass: 0.0825}
    joint:
      axis: [0, 0, 1]
      position: [0.0, 0.0, 0.0]
      range: [-1.57, 1.57]
    sockets:                     # all on the moving half
      "+x": {position: [0.0515, 0.0, 0.0], normal: [1, 0, 0]}
      "+z": {position: [0.0, 0.0, 0.0305], normal: [0, 0, 1]}
      "-z": {position: [0.0, 0.0, -0.0305], normal: [0, 0, -1]}
    actuator:
      model: AX-18A
      stall_torque: 1.8          # N·m at 12 V
      no_load_speed: 10.0        # rad/s (97 rpm)
      # The AX firmware ramps torque over its compliance slope (32 ticks = 0.162 rad by
      # default): position gain kp = stall_torque / compliance_slope.
      compliance_slope: 0.162
      # Reflected rotor inertia (motor + 254:1 gearbox); the datasheet gives none, this is
      # an estimate of the right order that also keeps the stiff joint stable at dt = 5 ms.
      armature: 0.001
      # Back-EMF: a DC motor's torque falls linearly from stall torque at rest to zero at
      # no-load speed, i.e. a viscous damping of stall_torque / no_load_speed on the joint
      # (derived from the two keys above; it has no key of its own).
      # Dry friction (N·m) of the gearbox: the joint sticks until the drive exceeds it, like
      # the AX's compliance margin (a dead band of frictionloss / kp around the goal). The
      # shipped servo has none; `modbot calibrate` measures it (docs/calibration.md).
      frictionloss: 0.0
      # Dead time (s) between a goal and the servo acting on it (bus, firmware). Simulated
      # with MuJoCo's actuator delay (linear interpolation of the control history); 0 = none,
      # anything above 0 is at least one physics step.
      delay: 0.0
