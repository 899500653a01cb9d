"""Grid search for the route planner: A* on an occupancy grid and line-of-sight shortcutting.

* **A\\*** from cell to cell, 8-connected, step cost 1 or √2, octile heuristic
  h = max(|Δi|, |Δj|) + (√2 − 1)·min(|Δi|, |Δj|) (admissible, so paths are shortest on the grid).
  Diagonal moves may not cut an occupied corner.
* **Shortcutting.** Greedy line-of-sight pruning of a cell path: from a kept vertex, jump to the
  farthest later vertex whose straight segment crosses only free cells.

Grids are boolean (rows = y, columns = x), True = blocked; cells are (row, col).
"""

from __future__ import annotations

import heapq
import math

import numpy as np

_NEIGHBOURS = [(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)]


# --------------------------------------------------------------------------- grid algorithms
def astar(grid: np.ndarray, start: tuple[int, int], goal: tuple[int, int]) -> list | None:
    """Shortest 8-connected path on a boolean occupancy grid (True = blocked).

    ``start`` and ``goal`` are (row, col) cells. Returns the list of cells from start to goal
    (both included) or None if the goal cannot be reached. No corner cutting: a diagonal step is
    allowed only when both orthogonal neighbours are free.

    >>> g = np.zeros((3, 3), bool); g[1, 1] = True
    >>> astar(g, (0, 0), (2, 2))[0], len(astar(g, (0, 0), (2, 2)))
    ((0, 0), 5)
    """
    ny, nx = grid.shape
    for cell in (start, goal):
        if not (0 <= cell[0] < ny and 0 <= cell[1] < nx) or grid[cell]:
            return None
    sqrt2 = math.sqrt(2.0)

    def h(c):
        di, dj = abs(c[0] - goal[0]), abs(c[1] - goal[1])
        return max(di, dj) + (sqrt2 - 1.0) * min(di, dj)

    g_cost = {start: 0.0}
    parent = {start: None}
    heap = [(h(start), 0.0, start)]
    closed = set()
    while heap:
        _, g, cell = heapq.heappop(heap)
        if cell in closed:
            continue
        if cell == goal:
            path = []
            while cell is not None:
                path.append(cell)
                cell = parent[cell]
            return path[::-1]
        closed.add(cell)
        i, j = cell
        for di, dj in _NEIGHBOURS:
            ni, nj = i + di, j + dj
            if not (0 <= ni < ny and 0 <= nj < nx) or grid[ni, nj]:
                continue
            if di and dj and (grid[i + di, j] or grid[i, j + dj]):
                continue  # no corner cutting
            ng = g + (sqrt2 if di and dj else 1.0)
            nb = (ni, nj)
            if ng < g_cost.get(nb, math.inf):
                g_cost[nb] = ng
                parent[nb] = cell
                heapq.heappush(heap, (ng + h(nb), ng, nb))
    return None


def segment_free(grid: np.ndarray, a, b) -> bool:
    """True if the straight segment between cell centres a and b (row, col) crosses free cells only.

    Samples the segment every 1/4 cell and checks the cell under each sample, plus both cells
    touched when a sample falls near a cell corner is avoided by the dense sampling.
    """
    (i0, j0), (i1, j1) = a, b
    n = max(1, int(math.ceil(4 * max(abs(i1 - i0), abs(j1 - j0)))))
    t = np.linspace(0.0, 1.0, n + 1)
    ii = np.rint(i0 + t * (i1 - i0)).astype(int)
    jj = np.rint(j0 + t * (j1 - j0)).astype(int)
    ny, nx = grid.shape
    if ii.min() < 0 or jj.min() < 0 or ii.max() >= ny or jj.max() >= nx:
        return False
    return not grid[ii, jj].any()


def shortcut(grid: np.ndarray, cells: list) -> list:
    """Greedy line-of-sight pruning: keep a vertex only where a straight jump would hit an obstacle.

    Returns a sub-list of ``cells`` with the same first and last cell; every consecutive pair is
    joined by a segment for which ``segment_free`` holds.
    """
    if len(cells) <= 2:
        return list(cells)
    kept = [cells[0]]
    i = 0
    while i < len(cells) - 1:
        j = len(cells) - 1
        while j > i + 1 and not segment_free(grid, cells[i], cells[j]):
            j -= 1
        kept.append(cells[j])
        i = j
    return kept
