"""The Arduino sources (C wave core, player and bridge sketches), shipped as package data.

This folder stays the one source of truth at the top of the repository; pyproject.toml maps it
to ``modbot.firmware_sources`` so an installed wheel carries it too and ``modbot firmware``
reads it through importlib.resources. This file only makes the folder a package; the Arduino
builder compiles a sketch's own folder and never sees it.
"""
