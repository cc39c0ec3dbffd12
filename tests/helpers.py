"""Test helpers: tiny lattice-maze graph batches (networkx grids with blocked cells) and a training loop."""
from __future__ import annotations

import networkx as nx
import numpy as np
import torch

import torchrl_grmpn as tg


def maze_batch(num: int, size: int = 5, seed: int = 0, demo: bool = True):
    rng = np.random.default_rng(seed)
    graphs = []
    for _ in range(num):
        G = nx.grid_2d_graph(size, size)
        G.add_edges_from(((r, c), (r + 1, c + 1)) for r in range(size - 1) for c in range(size - 1))
        G.add_edges_from(((r, c + 1), (r + 1, c)) for r in range(size - 1) for c in range(size - 1))
        for n in list(G.nodes):
            if rng.random() < 0.2:
                G.remove_node(n)
        G = G.subgraph(max(nx.connected_components(G), key=len)).copy()
        G = nx.convert_node_labels_to_integers(G, ordering="sorted", label_attribute="rc")
        nx.set_node_attributes(G, {n: tuple(map(float, G.nodes[n]["rc"])) for n in G}, "pos")
        for n in G:
            del G.nodes[n]["rc"]
        graphs.append(tg.graphs.from_networkx(G, goal=int(rng.integers(len(G))), pos="pos", weight=None))
    gb = tg.graphs.with_expert(tg.graphs.stack(graphs))
    if demo:
        # demonstration nodes: a random half of the real nodes
        gb.set(tg.graphs.keys.DEMO_MASK, gb.get(tg.graphs.keys.NODE_MASK) & (
            __import__("torch").rand(gb.get(tg.graphs.keys.NODE_MASK).shape,
                                     generator=__import__("torch").Generator().manual_seed(seed)) < 0.5))
    return gb


def fit(loss_fn, train, updates: int, batch: int, lr: float = 3e-3) -> None:
    """``updates`` Adam steps of ``loss_fn`` on minibatches of ``batch`` graphs of ``train``, drawn from seed 0."""
    opt = torch.optim.Adam(loss_fn.parameters(), lr=lr)
    g = torch.Generator().manual_seed(0)
    for _ in range(updates):
        loss = loss_fn(train[torch.randint(0, train.batch_size[0], (batch,), generator=g)])["loss_imitation"]
        opt.zero_grad()
        loss.backward()
        opt.step()
