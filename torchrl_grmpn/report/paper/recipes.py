"""Our training recipes for the paper's rows, and the epoch budgets (the paper states none).

GrMPN rows train with :data:`GRMPN_RECIPE` (a residual node-state update, RMSProp at lr 3e-3 with a
cosine schedule, and for GrMPN-GN a max instead of a sum over out-neighbours) instead of the
paper's plain update at lr 1e-3: on the 12x12 mazes it reaches in 30 epochs a validation Acc the
paper's recipe does not reach in 60 (docs/design.md). On graphs where a neighbour's value alone cannot rank
the moves (all but the mazes and the basic-PRM forests) their slot logits also see the edge taken
(:data:`WEIGHTED_GRAPH_RECIPE`). Where at least 1% of the training nodes lie more than k hops from their goal
along the optimal path (:data:`NODES_BEYOND_K`: Table 1's mazes, Table 7's Tree-like graphs) the GrMPN rows also
train with k drawn from k..2k and validate and test at 2k (:data:`STEPS_RANGE_FACTOR`). Table 4's GrMPN rows trained
on PRM* roadmaps and Table 5's supervise every node of a training roadmap (Dijkstra labels them all at no extra
cost) with targets soft over the expert's excess costs (:data:`SOFT_TARGETS`) and test anytime; Table 4's train 24
epochs and test at k = 40 (:data:`PRM_STAR_BUDGET`, :data:`PRM_STAR_STEPS`; its zero-shot ``-T`` rows at 80,
:data:`ZERO_SHOT_STEPS`), Table 5's train at lr 1e-3, clipped,
at batch 8 for 30 epochs with k = 12 and horizon-masked steps (:data:`BAXTER_TRAINER`, :data:`BAXTER_BUDGET`,
:data:`BAXTER_STEPS`, :data:`BAXTER_TEST`). Tables 2, 3,
4, 5 and 7 have a GrMPN-BF row of ours
(:data:`~torchrl_grmpn.report.paper.tables.BELLMAN_LABEL`, :data:`BELLMAN_LOSS`). Each row carries its epoch
budget and patience (:data:`T1_BUDGET` and its neighbours: the paper states none). The baselines keep their papers' settings,
except that GVIN and VIN clip their gradients and VIN trains at lr 5e-3 on its final step's output
(:data:`BASELINE_TRAINER`, :data:`BASELINE_LOSS`): without that both stall near their first epochs'
accuracy.
"""
from __future__ import annotations

from torchrl_grmpn.objectives.imitation import BELLMAN_LOSS

__all__ = ["GRMPN_RECIPE", "WEIGHTED_GRAPH_RECIPE", "GVIN_DENSE_GRAPH_RECIPE", "BASELINE_TRAINER", "BASELINE_LOSS",
           "PAPER_TRAINER", "T1_BUDGET",
           "IRREGULAR_BUDGET", "ROADMAP_BUDGET", "BAXTER_TRAINER", "BAXTER_TEST", "BAXTER_BUDGET", "BAXTER_STEPS",
           "BAXTER_LOSS", "BELLMAN_LOSS", "SOFT_TARGETS", "SMALL_GRAPH_RECIPE", "PRM_STAR_BUDGET", "PRM_STAR_STEPS",
           "ZERO_SHOT_STEPS", "STEPS_RANGE_FACTOR",
           "NODES_BEYOND_K", "MIN_NODES_BEYOND_K", "steps_range_recipe", "steps_range_entries"]

#: our training recipe for every GrMPN row: preset entries of the model (``"gn"``: GrMPN-GN only) and trainer
GRMPN_RECIPE = {"model": {"state_update": "residual"}, "gn": {"aggregate": "max"},
                "trainer": {"lr": 0.003, "lr_schedule": "cosine"}}
#: model entries of the GrMPN rows on graphs where a value readout cannot plan exactly (``Row.value_ranks_moves``
#: false: every row but Table 1's unit-cost lattices and the basic-PRM forests, which have one path per pair):
#: the slot logit also sees the edge it takes (``readout="q"``). With the value readout even the exact
#: cost-to-go picks an optimal move on only 48% of the Dense test nodes and 42% of the PRM* roadmap nodes, and
#: on every node of a maze or a forest (``grmpn analysis readout``; docs/design.md)
WEIGHTED_GRAPH_RECIPE = {"readout": "q"}
#: model entries of Table 2's GVIN rows (Dense graphs): a kernel that can discount each edge (a softmax with a
#: dropped entry, so that the values fall with the path length, not the hop count) and the edge's share of the
#: backup as the move's score. Chosen per family on 200 validation graphs of the test size that no split holds
#: (GVIN-10, Acc / Succ): on Dense 44.56 / 91.84 with the discounted kernel alone and 46.71 / 96.21 with the Q
#: readout as well; on Sparse, whose 10-node training graphs are mostly trees, 68.97 / 75.13 against the softmax
#: kernel's 73.40 / 83.49, so Table 3 keeps GVIN's own; on PRM* roadmaps (Table 4, one demonstration per roadmap)
#: 18.81 / 17.04 against 32.06 / 70.01 on the validation roadmaps, and on Tree-like graphs (Table 7) 68.32 / 52.29
#: against 80.28 / 88.92 on 200 validation graphs of the test size, so Tables 4 and 7 keep it too (docs/probes.md)
GVIN_DENSE_GRAPH_RECIPE = {"kernel_norm": "discounted", "readout": "q"}
#: GrMPN rows whose training graphs have nodes more than k hops from their goal (:data:`NODES_BEYOND_K`) also train
#: with k drawn from k..2k per batch and validate and test at 2k (k the paper's: 10/15/20 by maze size, 20 on
#: irregular graphs), so that those nodes receive value information and the shared step learns an update that
#: keeps improving when run longer, and supervise step t only at nodes at most t hops out along the expert's
#: path (``GrMPNImitationLoss(horizon_mask=True)``), so that the early steps are not taught to guess where no
#: value can have arrived; docs/design.md measures the effect per row
STEPS_RANGE_FACTOR = 2
#: fraction of the training nodes more than k hops from their goal along the optimal path, by training set (k of
#: its GrMPN rows; ``grmpn analysis hops --data data/<set> --split train --graphs 500``,
#: ``beyond_<k>``; the 1000- and 5000-maze sets share the 200-maze sets' generator). Rows train over a range of k
#: where it is at least :data:`MIN_NODES_BEYOND_K`
NODES_BEYOND_K = {"maze12": 0.156, "maze16": 0.134, "maze20": 0.089, "treelike50": 0.021, "sparse100": 0.0004,
                  "sparse10": 0.0, "dense100": 0.0, "dense10": 0.0}
MIN_NODES_BEYOND_K = 0.01
#: trainer entries of the baselines' presets, by model preset
BASELINE_TRAINER = {"gvin": {"clip_norm": 1.0}, "vin": {"lr": 0.005, "clip_norm": 1.0}}
#: loss entries of the baselines' presets, by model preset (VIN supervises its last step, as VIN did)
BASELINE_LOSS = {"vin": {"deep_supervision": False}}
PAPER_TRAINER = {"optimizer": "rmsprop", "lr": 0.001, "lr_schedule": "none", "batch_size": 32}
#: epoch budget and early-stopping patience of Table 1's rows, by model family and training-set size: fewer
#: epochs on more mazes (about the same number of updates), the same epochs for every model. The baselines train
#: at a constant learning rate and stop after 10 (5000 mazes: 5) epochs without a better validation Acc; GrMPN's
#: patience equals its budget so that early stopping never cuts its cosine schedule short, and so does GPPN's, as
#: its code trains every epoch of its budget: it learns in a plateau and then a rise, and patience 10 stopped
#: GPPN-200 on 20×20 at epoch 46 (docs/history.md). Selection is on validation Acc either way
T1_BUDGET = {"grmpn": {200: (120, 120), 1000: (30, 30), 5000: (10, 10)},
             "baseline": {200: (120, 10), 1000: (30, 10), 5000: (10, 5)}}
#: budget of the irregular-graph rows (8571 training graphs; Tables 2, 3, 7) and of Table 4's roadmap rows
#: (2000 roadmaps of 200 nodes)
IRREGULAR_BUDGET, ROADMAP_BUDGET = (8, 8), (4, 4)
#: Table 4's GrMPN rows trained on PRM* roadmaps and Table 5's supervise every node of a training roadmap (Dijkstra labels them all
#: at no extra cost) with targets soft over the expert's excess costs, :math:`\mathrm{softmax}(-(q_{ik} - d_i)/\tau)`
#: with :math:`\tau` 0.05 of the mean edge cost (GrMPN-BF's targets, :data:`BELLMAN_LOSS`), so that a near-tied
#: runner-up is ranked by how much worse it is; on 72.6% of the test nodes the runner-up is within 1%
#: (``grmpn analysis gaps``; docs/probes.md, issue 37)
SOFT_TARGETS = {k: BELLMAN_LOSS[k] for k in ("target_temperature", "temperature_unit")}
#: GrMPN rows trained on graphs smaller than every graph they are tested on (Tables 2 and 3's ``-10`` rows, 10 nodes
#: to 100 and 150; Table 7's, Tree-like 50 to 150, and so Table 4's zero-shot ``-T`` rows): the same soft targets,
#: and tested anytime (validation, at the training size, scores them as trained), so that the steps a small graph
#: never needed cannot make a walk on a larger one worse; the larger graphs also hold near-ties the small ones lack
#: (Table 7: 25.2% of the test nodes against 5.4% of the validation nodes)
SMALL_GRAPH_RECIPE = {"loss_params": SOFT_TARGETS, "trainer_params": {"test_anytime": True}}
#: their budget: 24 epochs of the 2000 roadmaps (cosine over the whole run); 12 leave GrMPN-GN 1.6 Acc short
PRM_STAR_BUDGET = (24, 24)
#: their test k on both roadmap sizes, run anytime (:mod:`~torchrl_grmpn.modules.anytime`): each node keeps the move
#: of the step whose greedy walk reaches the goal cheapest, so the 20 steps more than the paper's k = 20 on 200 nodes
#: never make a walk worse
PRM_STAR_STEPS = 40
#: the test k of Table 4's zero-shot ``-T`` rows (Table 7's Tree-like models on roadmaps), anytime on both roadmap
#: sizes, chosen on the validation roadmaps of ``prm2d_200`` and ``prm2d_200_k10`` (Table 7's GrMPN-GAT, Acc at
#: k = 40 / 80 / 160: 62.44 / 63.36 / 63.36 and 80.27 / 81.24 / 81.25): a model trained on graphs a third the
#: size keeps improving past k = 40 and stops by 80 (docs/probes.md, issue 37)
ZERO_SHOT_STEPS = 80
#: Table 5's rows: 30 epochs of the 280 training roadmaps at batch 8 (1,050 optimizer updates, against 72 at the
#: 8 epochs of batch 32 before), patience equal to the budget so that the cosine schedule runs to its end
BAXTER_BUDGET = (30, 30)
#: Table 5's GrMPN rows train at lr 1e-3 with gradients clipped to norm 1 (cosine schedule and residual update
#: kept): at 3e-3 GN-GrMPN-GAT's loss stays at ln K (uniform over the ~20 slots) and its value head collapses.
#: Batch 8 gives four times the updates per epoch at the same cost per roadmap
BAXTER_TRAINER = {"lr": 0.001, "clip_norm": 1.0, "batch_size": 8}
#: Table 5's GrMPN-GAT / GN rows test anytime at their k (validation, and so selection, scores them as trained):
#: each node keeps the move of the step whose greedy walk reaches the goal cheapest. On the shipped
#: ``grmpn-gat-baxter`` it lifts Succ from 88.53 to 95.74 at k = 12 (96.51 at k = 24, where without it Succ falls to
#: 73.83; docs/probes.md, issue 37)
BAXTER_TEST = {"test_anytime": True}
#: Table 5's k: the optimal paths of the 300-node training roadmaps take at most 8 hops and those of the ~1200-node
#: test roadmaps at most 9 (``grmpn analysis hops --data data/baxter --split test``), so
#: 12 steps reach every node with value information, at 0.6 of the cost of the paper's 20; step t supervises only
#: the nodes at most t expert hops from the goal (``horizon_mask``)
BAXTER_STEPS = 12
BAXTER_LOSS = {"horizon_mask": True}


def steps_range_recipe(k: int) -> dict:
    """Loss and trainer entries of training over a range of k: k drawn from k..2k, horizon-masked, tested at 2k.

    Examples:
        >>> steps_range_recipe(15)
        {'loss': {'train_steps': [15, 30], 'horizon_mask': True}, 'trainer': {'eval_steps': 30}}
    """
    return {"loss": {"train_steps": [k, k * STEPS_RANGE_FACTOR], "horizon_mask": True},
            "trainer": {"eval_steps": k * STEPS_RANGE_FACTOR}}


def steps_range_entries(model: str, train_set: str, k: int) -> dict:
    """Row entries of :func:`steps_range_recipe` for GrMPN where enough training nodes are more than k hops out
    (:data:`NODES_BEYOND_K`), else none."""
    if not model.startswith("grmpn") or NODES_BEYOND_K[train_set] < MIN_NODES_BEYOND_K:
        return {}
    recipe = steps_range_recipe(k)
    return {"loss_params": recipe["loss"], "trainer_params": recipe["trainer"]}
