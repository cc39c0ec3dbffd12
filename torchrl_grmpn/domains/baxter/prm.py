"""Batched PRM* in Baxter's joint space, every step vectorised on the checker's device.

1. sample configurations uniformly within the joint limits, in batches, until ``n`` are free;
2. connect each to its :math:`k` nearest neighbours in joint space, with the PRM* constant

   .. math:: k = \\lceil e\\,(1 + 1/d)\\,\\log n \\rceil, \\qquad d = 7;

3. validate all candidate edges together, coarse to fine, at ``resolution`` of every joint's range
   (the states OMPL's discrete motion validator checks): each level checks, in one batch, states of
   every surviving edge at half the previous spacing; an edge is dropped at its first colliding level.

Edge costs are joint-space Euclidean lengths :math:`\\|q_j - q_i\\|_2` (what OMPL's real vector space
measures).

Shapes:
    - returns ``pos [N, 7]`` (float64), ``edges [E, 2]`` (both directions), ``cost [E]``.

Examples:
    >>> import numpy as np
    >>> from torchrl_grmpn.domains.baxter.scene import random_scene
    >>> from torchrl_grmpn.domains.baxter.torch_checker import TorchChecker
    >>> chk = TorchChecker(random_scene(np.random.default_rng(0)))
    >>> pos, edges, cost = batched_prm(chk, 50, np.random.default_rng(0))
    >>> pos.shape, edges.shape[1], bool((cost > 0).all())
    ((50, 7), 2, True)
"""
from __future__ import annotations

import math
from typing import Tuple

import numpy as np
import torch

__all__ = ["batched_prm", "prm_star_k", "motion_steps", "motion_states"]


def prm_star_k(n: int, dim: int = 7) -> int:
    """The PRM* neighbour count :math:`\\lceil e (1 + 1/d) \\log n \\rceil`."""
    return int(math.ceil(math.e * (1.0 + 1.0 / dim) * math.log(max(n, 2))))


def motion_steps(a: torch.Tensor, b: torch.Tensor, resolution: float, joint_range: torch.Tensor) -> torch.Tensor:
    """Number of steps :math:`n` of each straight joint-space motion ``a -> b``: long ``[...]``.

    Every joint moves at most ``resolution`` of its range :math:`r_j` per step:

    .. math:: n = \\max\\bigl(1,\\ \\lceil \\max_j |b_j - a_j| / (\\text{resolution}\\; r_j) \\rceil\\bigr).

    The motion's checked states are :math:`q(i/n) = a + (i/n)(b - a)`, :math:`0 < i < n` (the edge
    validation of :func:`batched_prm`; :func:`motion_states` lists them along a path).

    Shapes:
        - ``a``, ``b``: ``[..., 7]`` (float64); ``joint_range``: ``[7]``; returns ``[...]``.
    """
    return ((b - a).abs() / (resolution * joint_range)).amax(-1).ceil().clamp_min(1).long()


def motion_states(path: np.ndarray | torch.Tensor, joint_range: np.ndarray, resolution: float = 0.01) -> np.ndarray:
    """Every state the roadmap's edge validation checks along the joint-space polyline ``path``, in order.

    Segment :math:`t` (from :math:`q_t` to :math:`q_{t+1}`, :math:`n_t` steps by :func:`motion_steps`)
    contributes :math:`q_t + (i/n_t)(q_{t+1} - q_t)` for :math:`0 \\le i < n_t`; the last node closes the
    list. So the result holds the path's nodes and, between them, exactly the interior states
    :func:`batched_prm` checks on that edge (the same float64 arithmetic, bit for bit).

    Shapes:
        - ``path``: ``[T, 7]`` (``T >= 1``); ``joint_range``: ``[7]``; returns ``[S, 7]`` float64 with
          :math:`S = 1 + \\sum_t n_t`.

    Examples:
        >>> q = np.array([[0.0] * 7, [0.3] + [0.0] * 6])
        >>> motion_states(q, np.ones(7), resolution=0.1)[:, 0].round(6).tolist()
        [0.0, 0.1, 0.2, 0.3]
    """
    q = torch.as_tensor(np.asarray(path.detach().cpu() if torch.is_tensor(path) else path, dtype=np.float64))
    if q.ndim != 2 or q.shape[0] < 1 or q.shape[1] != 7:
        raise ValueError(f"path must have shape [T, 7] with T >= 1, got {list(q.shape)}")
    if not 0 < resolution <= 1:
        raise ValueError(f"resolution must be in (0, 1], got {resolution}")
    rng_t = torch.as_tensor(np.asarray(joint_range, dtype=np.float64))
    a, b = q[:-1], q[1:]
    n = motion_steps(a, b, resolution, rng_t)  # [T - 1]
    seg = torch.repeat_interleave(torch.arange(len(n)), n)  # segment of every state
    i = torch.arange(len(seg)) - torch.repeat_interleave(torch.cumsum(n, 0) - n, n)  # 0 .. n_t - 1
    t = (i.to(torch.float64) / n[seg].to(torch.float64))[:, None]
    states = a[seg] + t * (b - a)[seg]
    return torch.cat([states, q[-1:]]).numpy()


def _sample_free(checker, n: int, rng: np.random.Generator, max_rounds: int = 200) -> np.ndarray:
    arm = checker.arm
    got, need = [], n
    for _ in range(max_rounds):
        q = arm.sample(max(2 * need, 64), rng)
        free = ~checker.check(torch.from_numpy(q)).cpu().numpy()
        got.append(q[free])
        need -= int(free.sum())
        if need <= 0:
            return np.concatenate(got)[:n]
    raise RuntimeError(f"could not sample {n} free configurations in {max_rounds} rounds (scene too cluttered?)")


def _validate_edges(
    checker, pos: torch.Tensor, pairs: torch.Tensor, resolution: float, joint_range: torch.Tensor
) -> torch.Tensor:
    """Boolean ``[E]``: every checked state of each pair's straight joint-space segment is free.

    An edge of ``n`` steps (the largest joint move over ``resolution`` of that joint's range, rounded
    up) has the interior states :math:`q(i/n)`, :math:`0 < i < n`. With :math:`L = \\lfloor \\log_2 n \\rfloor`,
    state :math:`i = o\\, 2^v` (:math:`o` odd) is checked at level :math:`L - v`, so level 0 holds one state
    near the middle, each level halves the spacing, and every state is checked once. Each level checks
    the states of all edges still alive in one batch; an edge is dropped at its first colliding level.
    """
    dev = pos.device
    a, b = pos[pairs[:, 0]], pos[pairs[:, 1]]
    n = motion_steps(a, b, resolution, joint_range)  # [E] steps
    top = torch.floor(torch.log2(n.to(torch.float64))).long()  # L per edge (n >= 2**L)
    alive = torch.ones(len(pairs), dtype=torch.bool, device=dev)
    max_level = int(top.max()) if len(pairs) else -1
    for lvl in range(max_level + 1):
        idx = torch.nonzero(alive & (top >= lvl)).squeeze(-1)
        if idx.numel() == 0:
            break
        odd = 2 * torch.arange(2**lvl, device=dev) + 1  # [m]: level 0 holds only i = 2**L
        i = odd[None] * (2 ** (top[idx] - lvl))[:, None]  # [e, m]
        ok = i < n[idx, None]
        e, col = ok.nonzero(as_tuple=True)
        if e.numel() == 0:
            continue
        t = (i[e, col].to(pos.dtype) / n[idx[e]].to(pos.dtype))[:, None]
        states = a[idx[e]] + t * (b - a)[idx[e]]
        bad = checker.check(states)
        alive[idx[e[bad]]] = False
    return alive


def batched_prm(
    checker,
    num_nodes: int,
    rng: np.random.Generator,
    k: int | None = None,
    resolution: float = 0.01,
    fixed: np.ndarray | None = None,
) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Build a PRM* roadmap with a batched collision checker.

    Args:
        checker: a :class:`~torchrl_grmpn.domains.baxter.torch_checker.TorchChecker` (or anything with
            ``check(q [B, 7]) -> [B] bool`` and an ``arm``).
        num_nodes: number of roadmap nodes (``fixed`` included).
        rng: the numpy generator every random draw comes from.
        k: neighbours per node; default :func:`prm_star_k`.
        resolution: edge checking step as a fraction of every joint's range.
        fixed: ``[F, 7]`` configurations that must be nodes ``0..F-1`` (e.g. a start and a goal).
    """
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    if num_nodes < 2:
        raise ValueError(f"num_nodes must be >= 2, got {num_nodes}")
    if not 0 < resolution <= 1:
        raise ValueError(f"resolution must be in (0, 1], got {resolution}")
    fixed = np.zeros((0, 7)) if fixed is None else np.asarray(fixed, dtype=np.float64).reshape(-1, 7)
    q = np.concatenate([fixed, _sample_free(checker, num_nodes - len(fixed), rng)])
    k = prm_star_k(num_nodes) if k is None else int(k)
    dev = checker.device
    pos = torch.as_tensor(q, dtype=torch.float64, device=dev)
    d = torch.cdist(pos, pos)
    d.fill_diagonal_(float("inf"))
    kk = min(k, num_nodes - 1)
    nn = d.topk(kk, largest=False).indices  # [N, k]
    src = torch.arange(num_nodes, device=dev)[:, None].expand(-1, kk)
    lo, hi = torch.minimum(src, nn).reshape(-1), torch.maximum(src, nn).reshape(-1)
    pairs = torch.unique(lo * num_nodes + hi)
    pairs = torch.stack([pairs // num_nodes, pairs % num_nodes], -1)
    rng_t = torch.as_tensor(checker.arm.joint_range, dtype=torch.float64, device=dev)
    ok = _validate_edges(checker, pos, pairs, resolution, rng_t)
    pairs = pairs[ok]
    cost = torch.linalg.vector_norm(pos[pairs[:, 1]] - pos[pairs[:, 0]], dim=-1)
    edges = torch.cat([pairs, pairs.flip(-1)]).cpu().numpy().astype(np.int64)
    cost = torch.cat([cost, cost]).cpu().numpy()
    return q, edges, cost
