r"""
Training from TorchRL configs
=============================

The project registers its config dataclasses (``env``, ``model``, ``loss``, ``trainer`` and the
primary ``grmpn_train``) in Hydra's ``ConfigStore`` next to TorchRL's own entries of
:mod:`torchrl.trainers.algorithms.configs` (``replay_buffer``, ``storage``, ``sampler``,
``logger``, ``optimizer``, ...). A config therefore composes both: the paper's presets for the
dataset and the model, TorchRL's nodes for the data pipeline and the logger. ``grmpn train`` runs
the same compose, so every override below works on the command line too, e.g.
``grmpn train env=maze12 model=grmpn_gat +storage=lazy_tensor +sampler=without_replacement``.

The objective is the imitation loss with deep supervision over the :math:`k` step outputs,

.. math::
    \mathcal L = \frac1k \sum_{t=1}^{k} \frac{1}{|S|} \sum_{s \in S} -\log \pi^{(t)}(a^*_s \mid s).

``GRMPN_TUTORIAL_SCALE=tiny`` shrinks the run.
"""

# %%
# Compose a config
# ----------------
import os
import tempfile

import matplotlib.pyplot as plt
import torch
from hydra.core.config_store import ConfigStore
from omegaconf import OmegaConf

import torchrl_grmpn as tg
from torchrl_grmpn.trainers.build import build_trainer, load_splits
from torchrl_grmpn.trainers.config import compose, register_configs

TINY = os.environ.get("GRMPN_TUTORIAL_SCALE", "full") == "tiny"
workdir = tempfile.mkdtemp(prefix="grmpn-tut4-")
register_configs()
repo = ConfigStore.instance().repo
for group in ("env", "model", "loss", "trainer", "replay_buffer", "storage", "sampler", "logger"):
    names = sorted(name.removesuffix(".yaml") for name in repo.get(group, {}))
    print(f"{group:>13}: {', '.join(names)}")

# %%
# The paper's 12x12 maze preset and GrMPN-GAT, shrunk here (smaller splits, a few epochs), with
# TorchRL's replay buffer, storage, sampler and CSV logger nodes selected by name:

size, splits = (8, "{train: 16, val: 8, test: 8}") if TINY else (12, "{train: 300, val: 50, test: 100}")
cfg = compose([
    "env=maze12", f"env.params.size={size}", f"env.splits={splits}", f"env.root={workdir}/maze",
    "model=grmpn_gat", f"model.steps={6 if TINY else 10}",
    f"trainer.epochs={2 if TINY else 10}", "trainer.batch_size=16", "trainer.optimizer=adam", "trainer.lr=3e-3",
    f"trainer.checkpoint_dir={workdir}/checkpoints", "trainer.progress_bar=false",
    "+replay_buffer=tensordict", "+storage=lazy_tensor", "+sampler=without_replacement",
    "+logger=csv", f"logger.log_dir={workdir}/logs", "logger.exp_name=tutorial4",
])
print(OmegaConf.to_yaml(cfg.model))
for group in ("replay_buffer", "storage", "sampler", "logger"):
    print(f"{group:>13} -> {cfg[group]._target_}")

# %%
# Build and train
# ---------------
# :func:`~torchrl_grmpn.trainers.build.build_trainer` generates the dataset when missing,
# instantiates every node (the model with Hydra's ``instantiate``, TorchRL's replay buffer over the
# training graphs, TorchRL's ``CSVLogger``) and returns a TorchRL ``Trainer``.

trainer = build_trainer(cfg)
print(type(trainer).__name__, "| logger:", type(trainer.logger).__name__)
trainer.train()

# %%
# Evaluate the best checkpoint (selected on the validation split) on the test split.

test = load_splits(cfg.env, ("test",))["test"]
test = test[0 : len(test)]
best = tg.trainers.load_model(f"{workdir}/checkpoints/best.pt")
with torch.no_grad():
    m = tg.metrics.evaluate(best, test, threshold=3.0)
print(f"test: Acc {m['acc']:.3f}  Succ {m['succ']:.3f}  Diff {m['diff']:.3f}")

# %%
# TorchRL's CSV logger wrote the training curves (loss, accuracy, validation metrics); plot them.

csv_dir = next(p for p in os.walk(f"{workdir}/logs") if any(f.endswith(".csv") for f in p[2]))
fig, ax = plt.subplots(figsize=(6, 3.5))
for name in sorted(f for f in csv_dir[2] if f.endswith(".csv") and any(w in f for w in ("loss", "acc", "succ"))):
    rows = [line.split(",") for line in open(os.path.join(csv_dir[0], name)).read().split()]
    if rows and len(rows[0]) == 2:
        steps, values = zip(*((float(a), float(b)) for a, b in rows))
        ax.plot(steps, values, marker="o", ms=3, label=name.removesuffix(".csv"))
ax.set_xlabel("step")
ax.legend(fontsize=8)
ax.set_title("TorchRL CSVLogger output")
fig.tight_layout()
plt.show()
