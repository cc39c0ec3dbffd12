"""One GrMPN-GAT processing step (forward + backward) vs an equivalent layer built from PyG's GATConv.

Data: 100 graphs x 200 nodes, each node linked to its 10 nearest neighbours (20 000 nodes, 200 000
edges), hidden width 16, 4 heads. Both layers compute attention over a node's out-neighbours with
edge features, aggregate the messages, and apply the same node-update MLP; GrMPN's runs on the padded
neighbour lists (gather + masked softmax over K), PyG's on the flat edge list (scatter softmax).

Usage: ``python benchmarks/message_passing.py [--quick] [--device cuda] [--threads N]``
"""
from __future__ import annotations

import argparse
import statistics

import torch

from _timing import timeit
from torchrl_grmpn.modules.gat import GATStep
from torchrl_grmpn.modules.mlp import MLP
from torchrl_grmpn.modules.ops import flat_index


def make_data(B: int, N: int, K: int, H: int, device: str, seed: int = 0):
    g = torch.Generator().manual_seed(seed)
    pos = torch.rand(B, N, 2, generator=g)
    d = torch.cdist(pos, pos)
    nbr = d.topk(K + 1, largest=False).indices[..., 1:]  # [B, N, K], no self
    mask = torch.ones(B, N, K, dtype=torch.bool)
    feats = [torch.randn(B, N, H, generator=g) for _ in range(3)]
    e_hat = torch.randn(B, N, K, H, generator=g)
    to = lambda t: t.to(device)  # noqa: E731
    return to(nbr), to(mask), [to(f) for f in feats], to(e_hat)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="fewer repeats")
    p.add_argument("--device", default="cpu")
    p.add_argument("--threads", type=int, default=None)
    p.add_argument("--graphs", type=int, default=100)
    p.add_argument("--nodes", type=int, default=200)
    p.add_argument("--degree", type=int, default=10)
    p.add_argument("--hidden", type=int, default=16)
    p.add_argument("--heads", type=int, default=4)
    a = p.parse_args(argv)
    try:
        from torch_geometric.nn import GATConv
    except ImportError:  # pragma: no cover
        print("torch_geometric is not installed (pip install torchrl_grmpn[pyg])")
        return 1
    if a.threads:
        torch.set_num_threads(a.threads)
    torch.manual_seed(0)
    B, N, K, H, A, dev = a.graphs, a.nodes, a.degree, a.hidden, a.heads, a.device
    nbr, mask, (r, h, v), e_hat = make_data(B, N, K, H, dev)
    gamma = torch.tensor(0.99, device=dev)
    index = flat_index(nbr)

    ours = GATStep(H, heads=A).to(dev)

    def run_ours():
        edges = ours.prepare_edges(e_hat)
        out, _ = ours(r, h, v, None, edges, index, mask, gamma)
        out.sum().backward()

    # PyG: messages flow from the out-neighbour j (source) to i (target), as in GrMPN
    conv = GATConv(H, H, heads=A, concat=False, edge_dim=H, add_self_loops=False).to(dev)
    node_update = MLP(2 * H, H, H, 2).to(dev)
    tgt = torch.arange(B * N, device=dev).repeat_interleave(K)
    edge_index = torch.stack([index, tgt])
    edge_attr = e_hat.reshape(-1, H)

    def run_pyg():
        x = (r + gamma * v).reshape(B * N, H)
        m = conv(x, edge_index, edge_attr)
        out = node_update(torch.cat([m, h.reshape(B * N, H)], -1))
        out.sum().backward()

    warmup, repeat = (2, 5) if a.quick else (5, 20)
    t_ours = timeit(run_ours, warmup, repeat, dev)
    t_pyg = timeit(run_pyg, warmup, repeat, dev)
    mo, mp = statistics.median(t_ours), statistics.median(t_pyg)
    print(f"data: {B} graphs x {N} nodes x {K} out-edges ({B * N} nodes, {B * N * K} edges), hidden {H}, heads {A}, "
          f"device {dev}, threads {torch.get_num_threads()}")
    print(f"GrMPN-GAT step (padded gather + masked softmax): {mo * 1e3:8.2f} ms (median of {repeat})")
    print(f"PyG GATConv-based step (flat edge list):         {mp * 1e3:8.2f} ms (median of {repeat})")
    print(f"speed-up GrMPN / PyG: {mp / mo:.2f}x (target >= 2x)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
