# An example world for the bench twin (docs/twin.md): a bench that is not the search's model.
# modbot emulator --robot ROBOT --world sim_models/worlds/perturbed.yaml
format: modbot-twin-world
floor:
  friction_scale: 0.6        # a slipperier floor than the search's (sliding, torsional, rolling x 0.6)
mass:
  scale: 1.15                # every module 15 % heavier (cables, glue, screws); inertia follows
servo:
  scale:
    no_load_speed: 0.7       # a servo at 70 % of the search's top speed (a tired supply, old gears)
  actuator:
    delay: 0.02              # 20 ms of dead time between a goal and its effect
supply:
  voltage: 12.0
  resistance: 0.2            # ohm: a thin cable to a bench supply
