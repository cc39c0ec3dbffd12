"""Measurements beside the paper: planning at scale (:mod:`~torchrl_grmpn.report.experiments.scale`), the learned
updates past their training size (:mod:`~torchrl_grmpn.report.experiments.deep`), costs the graph does not give
(:mod:`~torchrl_grmpn.report.experiments.hidden`, with how well a terrain-types map can be read:
:mod:`~torchrl_grmpn.report.experiments.type_reading`), and analyses of datasets and planners
(:mod:`~torchrl_grmpn.report.experiments.analysis`)."""
