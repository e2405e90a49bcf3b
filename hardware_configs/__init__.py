"""The shipped hardware configs (one YAML per bench), package data of ``modbot.hardware_configs``.

This folder stays at the top of the repository, where the README's commands name it; pyproject.toml
maps it into the package so an installed wheel finds ``--hardware emerge_ax18a_u2d2`` by name too.
"""
