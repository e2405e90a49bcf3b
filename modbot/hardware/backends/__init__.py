"""ServoBus backends that talk no bytes: the MuJoCo bus (a robot in simulation as a bus)."""
