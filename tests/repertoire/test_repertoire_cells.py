"""The (m, j) grid: one feasibility rule and everything derived from it, for any max_modules."""

from __future__ import annotations

import numpy as np
import pytest

from modbot.repertoire import (
    CellError,
    cell_array,
    cell_count,
    feasible_cells,
    feasible_mask,
    format_cells,
    infeasible_reason,
    is_feasible,
    nearest_cells,
    parse_cell,
)


@pytest.mark.parametrize("max_modules", [1, 2, 5, 13, 20])
def test_cells_mask_and_count_agree_with_the_rule(max_modules: int) -> None:
    expected = {
        (m, j)
        for m in range(-2, max_modules + 3)
        for j in range(-2, max_modules + 3)
        if m >= 1 and j >= 0 and m + j <= max_modules
    }
    cells = feasible_cells(max_modules)
    assert cells == sorted(expected)  # sorted by (m, j), no duplicates
    assert cell_count(max_modules) == len(cells) == max_modules * (max_modules + 1) // 2
    for m in range(-2, max_modules + 3):
        for j in range(-2, max_modules + 3):
            assert is_feasible((m, j), max_modules) == ((m, j) in expected)
            assert (infeasible_reason((m, j), max_modules) is None) == ((m, j) in expected)
    mask = feasible_mask(max_modules)
    assert mask.shape == (max_modules, max_modules) and mask.dtype == bool
    assert {(int(i) + 1, int(j)) for i, j in zip(*np.nonzero(mask))} == expected


def test_the_paper_grid_has_210_cells() -> None:
    assert cell_count() == 210 and (20, 0) in feasible_cells() and (1, 19) in feasible_cells()


def test_reasons_name_the_broken_bound() -> None:
    assert "m >= 1" in (infeasible_reason((0, 3)) or "")
    assert "j >= 0" in (infeasible_reason((3, -1)) or "")
    assert "m + j <= 20" in (infeasible_reason((15, 6)) or "")
    small = infeasible_reason((3, 3), 5) or ""
    assert "m + j = 6" in small and "at most 5 modules" in small and "m + j <= 5" in small
    assert infeasible_reason((3, 3)) is None  # the same cell is fine on the paper's grid


def test_cell_array_places_values_and_drops_cells_outside_the_grid() -> None:
    grid = cell_array({(1, 0): 0.5, (2, 3): 1.5, (4, 2): 9.0, (0, 1): 7.0}, 5)
    assert grid.shape == (5, 5)
    assert grid[0, 0] == 0.5 and grid[1, 3] == 1.5
    assert np.count_nonzero(~np.isnan(grid)) == 2  # (4, 2) has m + j > 5, (0, 1) has m < 1


def test_nearest_cells_by_manhattan_distance_then_cell() -> None:
    filled = {(1, 0), (3, 3), (5, 5), (4, 2)}
    assert nearest_cells((3, 2), filled) == [(3, 3), (4, 2), (1, 0)]
    assert nearest_cells((3, 2), filled, k=1) == [(3, 3)]
    assert nearest_cells((3, 2), set()) == []


@pytest.mark.parametrize(
    "text, cell",
    [("3,2", (3, 2)), (" 3, 2 ", (3, 2)), ("(1,0)", (1, 0)), ("10x4", (10, 4)), ("0,3", (0, 3)), ("3,-1", (3, -1))],
)
def test_parse_cell_reads_what_users_type(text: str, cell: tuple[int, int]) -> None:
    assert parse_cell(text) == cell
    assert parse_cell(format_cells([cell])) == cell


def test_parse_cell_explains_the_format() -> None:
    with pytest.raises(CellError, match=r"cannot read cell '3;2': write it as M,J .* e\.g\. 3,2"):
        parse_cell("3;2")


def test_format_cells() -> None:
    assert format_cells([(2, 2), (3, 1)]) == "2,2, 3,1"
