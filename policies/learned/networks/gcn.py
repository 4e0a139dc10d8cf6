"""The GCN exploration scorer's network and its input (paper section 4.1, "Weighted frontier exploration",
the GCN variant): three graph-convolution layers (torch_geometric's `GCNConv`, symmetric normalisation
with self loops) and a fully connected head over HTP's topological graph, one Q-value per node-direction.

Node features (`graph_input`), per node: the D node-direction features of F_A (D x F, the auto-encoder's
latents; zeros where no frame was seen from there), the time since the last visit as a fraction of the
episode's step limit, and the frontier mask (D: which node-directions have a frontier). A network built with
``distances=True`` also reads, per node, the straight-line distance from the robot to each node-direction's
representative frontier (D; 0 where none) and to the node itself, over `DISTANCE_SCALE`: what the
nearest-frontier rule decides by, which the F_A latents and the topology alone give only in hops (a choice of
ours; the paper names the features of F_A and the frontier mask). Edges: the graph's edges (consecutive nodes
the robot moved between), both ways. The Q-values of node-directions without a frontier are meaningless; the
scorer masks them.
"""

from __future__ import annotations

import itertools

import numpy as np
import torch
from torch import nn

DISTANCE_SCALE = 10.0  # m: the distance features' unit (a large house's rooms lie a few of them apart)


def input_dim(feature_dim: int, directions: int, distances: bool = False) -> int:
    return directions * feature_dim + 1 + directions + (directions + 1 if distances else 0)


def graph_input(graph, t: int, max_steps: int, pose=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x (N, `input_dim`) float32, edge_index (2, E) int64 with both directions, frontier mask (N, D))
    of a `policies.htp.graph.TopoGraph` at step ``t``; with the robot's ``pose`` (x, y, ...), the distance
    features too."""
    n, d = graph.num_nodes, graph.d
    age = (t - graph.last_visit.astype(np.float32)) / float(max(max_steps, 1))
    mask = graph.frontier_mask.copy()
    parts = [graph.features.reshape(n, -1).astype(np.float32), age.reshape(n, 1), mask.astype(np.float32)]
    if pose is not None:
        xy = np.asarray(pose, dtype=np.float64)[:2]
        to_frontier = np.hypot(*np.moveaxis(graph.representative - xy, -1, 0))
        to_node = np.hypot(*(graph.node_xy - xy).T).reshape(n, 1)
        parts += [np.where(mask, to_frontier, 0.0) / DISTANCE_SCALE, to_node / DISTANCE_SCALE]
    x = np.concatenate(parts, axis=1, dtype=np.float32)
    pairs = np.asarray(sorted(graph.edges), dtype=np.int64).reshape(-1, 2)
    edge_index = np.concatenate([pairs, pairs[:, ::-1]]).T.copy() if len(pairs) else np.zeros((2, 0), np.int64)
    assert x.shape == (n, input_dim(graph.feature_dim, d, pose is not None))
    return x, edge_index, mask


class GCNQNet(nn.Module):
    """Q-values (N, D) of the node-directions of a graph from `graph_input`'s x and edge_index (with the
    distance features when ``distances``)."""

    def __init__(self, feature_dim: int = 32, directions: int = 12, hidden: int = 128, distances: bool = False) -> None:
        super().__init__()
        from torch_geometric.nn import GCNConv

        self.feature_dim, self.directions, self.hidden = int(feature_dim), int(directions), int(hidden)
        self.distances = bool(distances)
        dims = [input_dim(self.feature_dim, self.directions, self.distances), self.hidden, self.hidden, self.hidden]
        self.convs = nn.ModuleList(GCNConv(a, b) for a, b in itertools.pairwise(dims))
        self.head = nn.Sequential(nn.Linear(self.hidden, self.hidden), nn.ReLU(), nn.Linear(self.hidden, directions))

    def forward(self, x: torch.Tensor, edge_index: torch.Tensor) -> torch.Tensor:
        for conv in self.convs:
            x = torch.relu(conv(x, edge_index))
        return self.head(x)

    def inputs(self, graph, t: int, max_steps: int, pose=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`graph_input` with the features this network reads (the robot's ``pose`` is needed for the
        distances)."""
        if self.distances and pose is None:
            raise ValueError("this GCN reads the distance features: pass the robot's pose")
        return graph_input(graph, t, max_steps, pose if self.distances else None)

    def q_values(self, graph, t: int, max_steps: int, pose=None) -> np.ndarray:
        """(N, D) Q-values of ``graph`` at step ``t`` (numpy in, numpy out, no gradient)."""
        x, edge_index, _ = self.inputs(graph, t, max_steps, pose)
        with torch.no_grad():
            return self(torch.from_numpy(x), torch.from_numpy(edge_index)).numpy()
