# A world distribution (docs/transfer.md): how a bench differs from the shipped model, in some
# measure, in every one of these. The transfer-risk check's default (modbot cells --risk) and a
# starting point for a search that should walk on benches it has not seen:
#   modbot evolve --algorithm map-elites --worlds sim_models/worlds/bench-spread.yaml --robust 2
# Each value is a range (uniform); a fitted world from `modbot calibrate --robot` is narrower.
format: modbot-twin-world
floor:
  friction_scale: {range: [0.6, 1.4]}      # floors: a waxed bench to a rubber mat
mass:
  scale: {range: [0.9, 1.2]}               # cables, screws, glue; every inertia follows
  one_module:                              # and one module of the robot heavier still
    scale: {range: [1.0, 1.25]}            #   (a battery, a sensor, a denser print, a cable loom)
    pick: {range: [0.0, 1.0]}              #   which: its share of the robot's modules in path order
servo:
  scale:
    stall_torque: {range: [0.7, 1.0]}      # a servo weaker than its datasheet (supply, wear, heat)
    no_load_speed: {range: [0.75, 1.0]}    # and slower
  actuator:
    delay: {range: [0.01, 0.035]}          # s of dead time from a goal to its effect (bus, firmware)
  backlash: {range: [0.0, 0.03]}           # rad of gear play
  deadband: {range: [0.0, 0.008]}          # rad of position error the servo ignores (compliance margin)
supply:
  voltage: {range: [11.2, 12.2]}           # V open-circuit: a bench supply or a charged 3S battery
  resistance: {range: [0.12, 0.4]}         # ohm of the supply, its cables and connectors: the sag under load
