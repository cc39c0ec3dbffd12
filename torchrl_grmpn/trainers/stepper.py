"""One optimisation step of imitation training, with gradient clipping and data-parallel averaging."""
from __future__ import annotations

import torch
import torch.distributed as dist
from tensordict import TensorDictBase
from torch import nn
from torchrl.trainers import OptimizationStepper

__all__ = ["ImitationStepper"]


class ImitationStepper(OptimizationStepper):
    r"""Backward, (all-reduce), clip and step for :class:`~torchrl_grmpn.objectives.GrMPNImitationLoss`.

    The loss stepped is the sum of the loss module's ``loss_*`` entries (``loss_imitation``, and
    ``loss_value`` with ``value_weight > 0``), as in TorchRL's trainer.

    Under data parallelism each of the :math:`W` ranks holds a shard of the global minibatch with
    :math:`n_r` supervised nodes and computes its masked mean loss :math:`L_r`. The gradient of the
    pooled loss over the global minibatch is the node-weighted average

    .. math::
        \nabla L = \sum_{r=1}^{W} \frac{n_r}{\sum_q n_q} \nabla L_r ,

    which this stepper obtains by back-propagating :math:`W n_r L_r / \sum_q n_q` on every rank and
    averaging gradients with ``torch.distributed.all_reduce``, the reduction that
    :class:`~torch.nn.parallel.DistributedDataParallel` performs. With one rank this is a plain
    step. Gradients are clipped to ``trainer.clip_norm`` (global L2 norm) after averaging.

    Examples:
        >>> stepper = ImitationStepper()
        >>> stepper.state_dict()
        {}
    """

    def step(self, trainer, sub_batch: TensorDictBase) -> TensorDictBase:
        optimizer = trainer.optimizer
        losses = trainer.compute_loss(sub_batch)
        # every loss_* entry, as TorchRL's trainer sums them (the imitation loss and, with value_weight, the value loss)
        loss = sum(v for k, v in losses.items() if isinstance(k, str) and k.startswith("loss"))
        params = [p for g in optimizer.param_groups for p in g["params"]]
        distributed = dist.is_available() and dist.is_initialized() and dist.get_world_size() > 1
        if distributed:
            world = dist.get_world_size()
            n_local = losses["num_targets"].to(torch.float64).reshape(1)
            n_total = n_local.clone()
            dist.all_reduce(n_total)
            scale = (world * n_local / n_total.clamp_min(1)).to(loss.dtype)
            (loss * scale.squeeze()).backward()
            for p in params:
                if p.grad is None:
                    p.grad = torch.zeros_like(p)
                dist.all_reduce(p.grad)
                p.grad.div_(world)
            # report the pooled global loss and accuracy
            with torch.no_grad():
                stats = torch.stack(
                    [losses["loss_imitation"].detach().double() * n_local.squeeze(),
                     losses["accuracy"].double() * n_local.squeeze()]
                )
                dist.all_reduce(stats)
                losses["loss_imitation"] = (stats[0] / n_total.squeeze().clamp_min(1)).to(loss.dtype)
                losses["accuracy"] = (stats[1] / n_total.squeeze().clamp_min(1)).to(loss.dtype)
                losses["num_targets"] = n_total.squeeze().to(losses["num_targets"].dtype)
        else:
            loss.backward()
        if trainer.clip_norm is not None:
            gn = nn.utils.clip_grad_norm_(params, trainer.clip_norm)
        else:
            gn = torch.linalg.vector_norm(
                torch.stack([p.grad.norm() for p in params if p.grad is not None])
            ) if any(p.grad is not None for p in params) else torch.zeros(())
        losses["grad_norm"] = gn.detach()
        optimizer.step()
        optimizer.zero_grad(set_to_none=True)
        return losses.detach()
