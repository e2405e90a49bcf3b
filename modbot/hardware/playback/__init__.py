"""The control loop on any ServoBus: time-true playback, rate guard, bus budget, limits, tracking.

Nothing here talks bytes; it drives a :class:`~modbot.hardware.bus.ServoBus`. Import from the
modules themselves (``modbot.hardware.playback.loop`` ...).
"""
