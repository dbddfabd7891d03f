"""The static part of the hospital planner: the waypoint graph as arrays for search and for
intersection tests, built once from the map and the waypoint file.

Group 6, Mobile Robot Control 2020 wiki (Control → Global path planning): waypoints before and
after doors, in rooms and corridors, seven of them 0.3 m in front of the cabinets with the heading
that faces them; links only where the waypoint file lists them, so the planner never checks links
against walls; the cost of a link is initialised (and hard-reset) to its Euclidean length; the
A* heuristic is the Euclidean distance, "calculated once, since all waypoints and destinations
are known beforehand". What changes online (the costs) lives in
:class:`pico_stack.planning.planner.PlannerState`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pico_stack.frames import readonly
from pico_stack.geometry import segments_intersect
from pico_stack.maps.model import VectorMap, WaypointGraph

__all__ = ["CabinetGoal", "PlannerGraph", "build_planner_graph"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BoolArray = NDArray[np.bool_]

#: Side (m) of the cells of the grid that finds the links near a detected point: on the bundled
#: hospital (links up to 1.6 m) a 0.25 m cell of the building is near about four links.
GRID_CELL_M = 0.25


@dataclass(frozen=True, slots=True)
class CabinetGoal:
    """Where to go for a cabinet: its ``waypoint`` and the ``heading_rad`` (map frame) that faces
    the cabinet there."""

    cabinet: int
    waypoint: int
    heading_rad: float


@dataclass(frozen=True, slots=True, eq=False)
class PlannerGraph:
    """The waypoint graph and the known obstacles, as read-only arrays.

    ``positions (N, 2)`` waypoints (m, map frame); ``links (E, 2)`` with ``i < j``, sorted, as
    in :class:`~pico_stack.maps.model.WaypointGraph`; ``lengths (E,)`` their Euclidean lengths;
    ``distances (N, N)`` the Euclidean distance between every two waypoints (the heuristic).
    Adjacency in CSR form: the neighbours of ``i`` are ``adj_node[adj_ptr[i]:adj_ptr[i + 1]]``
    through links ``adj_link[...]``, ascending by neighbour. ``edge_id (N, N)`` the link between
    two waypoints or -1. ``static_segments (S, 2, 2)`` walls and cabinets, against which the
    temporary first links are checked. ``door_segments (D, 2, 2)`` each door's centre line when
    closed and ``door_hits (E, D)`` whether link ``k`` passes through door ``d``. Link ``k`` runs
    from ``link_start[k]`` along ``link_dir[k]`` (``(E, 2)``; ``link_inv_len_sq`` ``1 / |dir|²``).
    The point grid (``grid_*``) lists, per cell, the links that pass within ``point_clearance_m``
    of it.
    """

    positions: FloatArray
    links: IntArray
    lengths: FloatArray
    distances: FloatArray
    adj_ptr: IntArray
    adj_node: IntArray
    adj_link: IntArray
    edge_id: IntArray
    cabinets: tuple[CabinetGoal, ...]
    static_segments: FloatArray
    door_segments: FloatArray
    door_hits: BoolArray
    link_start: FloatArray
    link_dir: FloatArray
    link_inv_len_sq: FloatArray
    point_clearance_m: float
    grid_origin: FloatArray
    grid_shape: tuple[int, int]
    grid_ptr: IntArray
    grid_links: IntArray

    @property
    def n_waypoints(self) -> int:
        return int(self.positions.shape[0])

    @property
    def n_links(self) -> int:
        return int(self.links.shape[0])

    def cabinet_goal(self, cabinet: int) -> CabinetGoal:
        """The waypoint and facing heading of ``cabinet``; ``KeyError`` if the graph has none."""
        for goal in self.cabinets:
            if goal.cabinet == cabinet:
                return goal
        raise KeyError(f"no waypoint for cabinet {cabinet}")

    def link_of(self, i: int, j: int) -> int:
        """The index of the link between waypoints ``i`` and ``j``, or -1."""
        return int(self.edge_id[i, j])

    def path_links(self, path: tuple[int, ...]) -> IntArray:
        """Indices of the links between consecutive waypoints of ``path`` (``(len - 1,)``)."""
        if len(path) < 2:
            return np.zeros(0, dtype=np.int64)
        ids = np.asarray(path, dtype=np.int64)
        return np.asarray(self.edge_id[ids[:-1], ids[1:]], dtype=np.int64)


def _adjacency(n: int, links: IntArray) -> tuple[IntArray, IntArray, IntArray]:
    both = np.concatenate([links, links[:, ::-1]])
    link_idx = np.concatenate([np.arange(links.shape[0])] * 2)
    order = np.lexsort((both[:, 1], both[:, 0]))
    both, link_idx = both[order], link_idx[order]
    ptr = np.zeros(n + 1, dtype=np.int64)
    np.add.at(ptr, both[:, 0] + 1, 1)
    return np.cumsum(ptr), both[:, 1].astype(np.int64), link_idx.astype(np.int64)


def _point_grid(
    a: FloatArray, b: FloatArray, clearance: float
) -> tuple[FloatArray, tuple[int, int], IntArray, IntArray]:
    """Cells of ``GRID_CELL_M`` covering the links' bounding boxes grown by ``clearance``; per
    cell (row-major, x fastest) the links whose grown box overlaps it."""
    lo = np.minimum(a, b) - clearance
    hi = np.maximum(a, b) + clearance
    origin = lo.min(axis=0) if lo.size else np.zeros(2)
    top = hi.max(axis=0) if hi.size else np.zeros(2)
    nx = max(math.ceil((top[0] - origin[0]) / GRID_CELL_M), 1)
    ny = max(math.ceil((top[1] - origin[1]) / GRID_CELL_M), 1)
    i0 = np.clip(np.floor((lo - origin) / GRID_CELL_M).astype(np.int64), 0, [nx - 1, ny - 1])
    i1 = np.clip(np.floor((hi - origin) / GRID_CELL_M).astype(np.int64), 0, [nx - 1, ny - 1])
    cells: list[list[int]] = [[] for _ in range(nx * ny)]
    for k in range(a.shape[0]):
        for iy in range(int(i0[k, 1]), int(i1[k, 1]) + 1):
            for ix in range(int(i0[k, 0]), int(i1[k, 0]) + 1):
                cells[iy * nx + ix].append(k)
    ptr = np.zeros(nx * ny + 1, dtype=np.int64)
    ptr[1:] = np.cumsum([len(c) for c in cells])
    flat = np.array([k for c in cells for k in c], dtype=np.int64)
    return origin, (nx, ny), ptr, flat


def build_planner_graph(
    graph: WaypointGraph, vector_map: VectorMap, *, point_clearance_m: float
) -> PlannerGraph:
    """The planner's arrays for ``graph`` on ``vector_map``.

    ``point_clearance_m`` (``planning.links.point_clearance_m``) sizes the point grid: a point
    farther than this from a link never meets it. Door ``d`` of the map is ``d`` in
    ``door_hits``; a graph's cabinet entries become :attr:`PlannerGraph.cabinets`.
    """
    pos = np.asarray(graph.positions, dtype=np.float64)
    links = np.asarray(graph.links, dtype=np.int64).reshape(-1, 2)
    n = pos.shape[0]
    a, b = pos[links[:, 0]], pos[links[:, 1]]
    diff = pos[:, None, :] - pos[None, :, :]
    distances = np.hypot(diff[..., 0], diff[..., 1])
    ptr, node, link_idx = _adjacency(n, links)
    edge_id = np.full((n, n), -1, dtype=np.int64)
    edge_id[links[:, 0], links[:, 1]] = np.arange(links.shape[0])
    edge_id[links[:, 1], links[:, 0]] = np.arange(links.shape[0])
    doors = (
        np.stack([d.closed_segment for d in vector_map.doors])
        if vector_map.doors
        else np.zeros((0, 2, 2))
    )
    door_hits = segments_intersect(
        a[:, None, :], b[:, None, :], doors[None, :, 0, :], doors[None, :, 1, :]
    ).reshape(links.shape[0], doors.shape[0])
    origin, shape, gptr, glinks = _point_grid(a, b, point_clearance_m)
    return PlannerGraph(
        positions=readonly(pos),
        links=readonly(links),
        lengths=readonly(np.asarray(graph.link_lengths, dtype=np.float64)),
        distances=readonly(distances),
        adj_ptr=readonly(ptr),
        adj_node=readonly(node),
        adj_link=readonly(link_idx),
        edge_id=readonly(edge_id),
        cabinets=tuple(
            CabinetGoal(c, int(wp), float(h)) for c, (wp, h) in enumerate(graph.cabinet_waypoints)
        ),
        static_segments=readonly(vector_map.static_segments()),
        door_segments=readonly(doors),
        door_hits=readonly(door_hits),
        link_start=readonly(a),
        link_dir=readonly(b - a),
        link_inv_len_sq=readonly(1.0 / np.maximum(np.einsum("ij,ij->i", b - a, b - a), 1e-300)),
        point_clearance_m=float(point_clearance_m),
        grid_origin=readonly(origin),
        grid_shape=shape,
        grid_ptr=readonly(gptr),
        grid_links=readonly(glinks),
    )
