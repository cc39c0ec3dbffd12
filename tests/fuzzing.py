"""Shared hypothesis set-up of the property-based tests (``tests/*/test_fuzz_*.py``).

Every property runs twice: a few hundred examples in ``make test`` and 10,000 in ``make test-all``
(the ``slow`` marker). A test takes the example count as its ``examples`` parameter and runs its
``@given`` property under :func:`fuzz_settings`::

    @pytest.mark.parametrize("examples", runs(200))
    def test_something(examples):
        @fuzz_settings(examples)
        @given(graph_specs())
        def prop(spec): ...
        prop()
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

import torchrl_grmpn as tg

#: examples of every property in the slow run
SLOW_EXAMPLES = int(__import__("os").environ.get("GRMPN_FUZZ_SLOW_EXAMPLES", 10_000))


def runs(fast: int, slow: int = SLOW_EXAMPLES) -> list:
    """``pytest.mark.parametrize`` values: ``fast`` examples by default, ``slow`` under ``-m slow``."""
    return [pytest.param(fast, id=f"{fast}"), pytest.param(slow, id=f"{slow}", marks=pytest.mark.slow)]


def fuzz_settings(examples: int):
    """Settings of one property: ``examples`` examples, no deadline, derandomised in the fast run.

    The fast run is derandomised (the same examples every run, so ``make test`` is reproducible);
    the slow run explores new ones. No example database is written (shared working trees).
    """
    return settings(
        max_examples=examples,
        deadline=None,
        derandomize=examples < SLOW_EXAMPLES,
        database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much],
    )


#: edge costs: zero, small, integer-like ties and arbitrary non-negative floats
COSTS = st.one_of(
    st.just(0.0),
    st.sampled_from([0.5, 1.0, 2.0, 3.25]),
    st.floats(min_value=0.0, max_value=100.0, allow_nan=False, allow_infinity=False, width=32),
)


@dataclasses.dataclass
class GraphSpec:
    """A raw graph as a user would hand it over: duplicates, self-loops and zero costs included."""

    n: int
    edges: list[tuple[int, int]]
    costs: list[float]
    pos: np.ndarray  # [n, D]
    goal: int
    directed: bool

    def canonical(self) -> dict[tuple[int, int], float]:
        """``{(i, j): cost}`` after the library's conventions: self-loops dropped, duplicates at their minimum."""
        out: dict[tuple[int, int], float] = {}
        pairs = list(zip(self.edges, self.costs))
        if not self.directed:
            pairs += [((v, u), c) for (u, v), c in pairs]
        for (u, v), c in pairs:
            c = float(np.float32(c))  # the batch stores float32 costs
            if u != v:
                out[(u, v)] = min(c, out.get((u, v), np.inf))
        return out

    def build(self):
        return tg.graphs.from_edge_list(
            self.edges, self.n, goal=self.goal, cost=self.costs, pos=self.pos, directed=self.directed
        )


@st.composite
def graph_specs(draw, max_nodes: int = 9, max_dim: int = 3, min_nodes: int = 1) -> GraphSpec:
    """Random graphs of 1..``max_nodes`` nodes: random degrees, isolated nodes, unreachable goals."""
    n = draw(st.integers(min_nodes, max_nodes))
    m = draw(st.integers(0, 3 * n))
    edges = draw(st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), min_size=m, max_size=m))
    costs = draw(st.lists(COSTS, min_size=m, max_size=m))
    dim = draw(st.integers(1, max_dim))
    pos = np.asarray(
        draw(st.lists(st.floats(-10, 10, allow_nan=False, width=32), min_size=n * dim, max_size=n * dim)),
        dtype=np.float64,
    ).reshape(n, dim)
    goal = draw(st.integers(0, n - 1))
    directed = draw(st.booleans())
    return GraphSpec(n, edges, costs, pos, goal, directed)


@st.composite
def graph_batches(draw, max_graphs: int = 4, max_nodes: int = 9, extra_pad: bool = True, **kw):
    """A stacked (padded) batch of 1..``max_graphs`` random graphs, with their specs."""
    specs = draw(st.lists(graph_specs(max_nodes=max_nodes, **kw), min_size=1, max_size=max_graphs))
    dim = specs[0].pos.shape[1]
    for s in specs:  # one position dimension per batch
        s.pos = np.resize(s.pos, (s.n, dim))
    gb = tg.graphs.stack([s.build() for s in specs])
    if extra_pad and draw(st.booleans()):
        _, N, Kk = gb.get(tg.graphs.keys.NBR).shape
        gb = tg.graphs.pad(gb, N + draw(st.integers(0, 3)), Kk + draw(st.integers(0, 2)))
    return specs, gb


def dense_costs(spec: GraphSpec) -> np.ndarray:
    """``[n, n]`` matrix of the canonical edge costs (``inf`` where there is no edge)."""
    A = np.full((spec.n, spec.n), np.inf)
    for (u, v), c in spec.canonical().items():
        A[u, v] = c
    return A


def scipy_cost_to_go(spec: GraphSpec) -> np.ndarray:
    """Cost-to-go to the goal by scipy's Dijkstra on the dense matrix (zero-cost edges kept)."""
    from scipy.sparse.csgraph import csgraph_from_dense, dijkstra

    A = dense_costs(spec)
    G = csgraph_from_dense(A.T, null_value=np.inf)  # reversed edges: distances *to* the goal
    return dijkstra(G, directed=True, indices=spec.goal)


def assert_names(err: BaseException, *words: str) -> None:
    """The error message names at least one of ``words`` (the argument or entry at fault)."""
    msg = str(err)
    assert any(w in msg for w in words), f"{type(err).__name__}({msg!r}) names none of {words}"


def permute_nodes(gb, seed: int):
    """Permute the nodes (sigma) and each node's slots (tau) of a batch; return it and the permutations."""
    K = tg.graphs.keys
    g = torch.Generator().manual_seed(seed)
    B, N, Kk = gb.get(K.NBR).shape
    sigma = torch.randperm(N, generator=g)
    inv = torch.argsort(sigma)
    tau = torch.stack([torch.randperm(Kk, generator=g) for _ in range(N)])
    out = gb.clone()
    tb = tau.expand(B, N, Kk)
    for key in (K.NBR, K.NBR_MASK, K.EDGE_COST):
        out.set(key, gb.get(key)[:, sigma].gather(2, tb))
    out.set(K.NBR, inv[out.get(K.NBR)])
    for key in (K.POS, K.NODE_MASK):
        out.set(key, gb.get(key)[:, sigma])
    present = gb.keys(include_nested=True)
    if K.NODE_X in present:  # observed features travel with their nodes and slots
        out.set(K.NODE_X, gb.get(K.NODE_X)[:, sigma])
    if K.EDGE_ATTR in present:
        attr = gb.get(K.EDGE_ATTR)
        out.set(K.EDGE_ATTR, attr[:, sigma].gather(2, tb.unsqueeze(-1).expand(*tb.shape, attr.shape[-1])))
    out.set(K.GOAL, inv[gb.get(K.GOAL)])
    return out, sigma, tau
