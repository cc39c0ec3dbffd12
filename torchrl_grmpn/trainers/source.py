"""The data source of imitation training: one item per epoch over a fixed set of graphs.

:class:`torchrl.trainers.Trainer` iterates over a *collector* and runs ``optim_steps_per_batch``
optimisation steps per item. Imitation learning has no environment to collect from, so
:class:`EpochSource` plays the collector's part: every item it yields stands for one pass over the
training graphs (its ``batch_size`` is the number of graphs, which the Trainer counts as frames),
and the optimisation steps of that pass draw minibatches from the dataset replay buffer.
"""
from __future__ import annotations

from typing import Any, Iterator

import torch
from tensordict import TensorDict, TensorDictBase

__all__ = ["EpochSource"]


class EpochSource:
    """Yields one empty TensorDict of ``batch_size=[num_graphs]`` per epoch.

    It implements the small part of the collector interface that :class:`~torchrl.trainers.Trainer`
    uses (iteration, ``set_seed``, ``shutdown``, ``init_random_frames``, ``state_dict``) so that the
    epoch counter is saved and restored with the rest of the trainer's checkpoint.

    Args:
        num_graphs: graphs per epoch (the frames the Trainer counts for one epoch).
        epochs: number of epochs to yield.

    Examples:
        >>> src = EpochSource(num_graphs=3, epochs=2)
        >>> [td.batch_size for td in src]
        [torch.Size([3]), torch.Size([3])]
        >>> src.epoch
        2
    """

    init_random_frames = 0

    def __init__(self, num_graphs: int, epochs: int) -> None:
        if num_graphs <= 0:
            raise ValueError(f"num_graphs must be > 0, got {num_graphs}")
        if epochs < 0:
            raise ValueError(f"epochs must be >= 0, got {epochs}")
        self.num_graphs = int(num_graphs)
        self.epochs = int(epochs)
        self.epoch = 0

    def __iter__(self) -> Iterator[TensorDictBase]:
        while self.epoch < self.epochs:
            self.epoch += 1
            yield TensorDict({}, batch_size=[self.num_graphs])

    def set_seed(self, seed: int, static_seed: bool = False) -> int:
        return seed

    def shutdown(self) -> None:
        return None

    def update_policy_weights_(self, *args, **kwargs) -> None:
        return None

    def state_dict(self) -> dict[str, Any]:
        return {"epoch": torch.tensor(self.epoch)}

    def load_state_dict(self, state_dict: dict[str, Any]) -> None:
        self.epoch = int(state_dict["epoch"])
