"""Reports, in two rooms and a lab: :mod:`~torchrl_grmpn.report.plots` (value maps per step, graphs with paths,
roadmaps, the arm, learning curves), :mod:`~torchrl_grmpn.report.paper` (the pipeline that trains the paper's
rows and writes docs/results.md) and :mod:`~torchrl_grmpn.report.experiments` (measurements: planning at scale,
analyses of datasets and planners)."""
from torchrl_grmpn.report.plots.figures import learning_curves, plot_graph_paths, value_maps

__all__ = ["value_maps", "plot_graph_paths", "learning_curves"]
