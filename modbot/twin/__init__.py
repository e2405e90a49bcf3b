"""The bench twin: an emulated bus whose servos are the joints of a simulated robot (docs/twin.md)."""
