"""Genome of a modular robot: the module tree, its operators and its file format."""

from modbot.genome.io import genome_from_dict, genome_to_dict, load_genome, save_genome
from modbot.genome.library import MAX_DEPTH, MAX_MODULES, RECT, SERVO, load_library
from modbot.genome.operators import (
    Limits,
    bounce_back,
    crossover,
    mutate_controller,
    mutate_morphology,
    random_genome,
)
from modbot.genome.tree import Genome, ModuleNode, rect, servo

__all__ = [
    "MAX_DEPTH",
    "MAX_MODULES",
    "RECT",
    "SERVO",
    "Genome",
    "Limits",
    "ModuleNode",
    "bounce_back",
    "crossover",
    "genome_from_dict",
    "genome_to_dict",
    "load_genome",
    "load_library",
    "mutate_controller",
    "mutate_morphology",
    "random_genome",
    "rect",
    "save_genome",
    "servo",
]
