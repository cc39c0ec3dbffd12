"""Measurements beside the paper: planning at scale (:mod:`~torchrl_grmpn.report.experiments.scale`) and analyses
of datasets and planners (:mod:`~torchrl_grmpn.report.experiments.analysis`)."""
