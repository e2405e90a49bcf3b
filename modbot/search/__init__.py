"""Search algorithms (EA, NSGA-II, MAP-Elites) and the run loop.

The repertoire they fill lives in `modbot.repertoire`; `Repertoire` and `feasible_cells` are
re-exported here for callers that import them from search.
"""

from modbot.repertoire import Repertoire, feasible_cells
from modbot.search.base import Individual, SearchAlgorithm
from modbot.search.ea import EvolutionaryAlgorithm
from modbot.search.map_elites import MapElites
from modbot.search.nsga2 import NSGA2

ALGORITHM_CLASSES: dict[str, type[SearchAlgorithm]] = {
    "ea": EvolutionaryAlgorithm,
    "nsga2": NSGA2,
    "map-elites": MapElites,
}

__all__ = [
    "ALGORITHM_CLASSES",
    "NSGA2",
    "EvolutionaryAlgorithm",
    "Individual",
    "MapElites",
    "Repertoire",
    "SearchAlgorithm",
    "feasible_cells",
]
