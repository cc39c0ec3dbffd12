"""Reports: markdown tables, figures (value maps per step, graphs with paths, learning curves), reproduction."""
from torchrl_grmpn.report.figures import learning_curves, plot_graph_paths, value_maps

__all__ = ["value_maps", "plot_graph_paths", "learning_curves"]
