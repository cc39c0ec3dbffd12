"""Figures: value maps per processing step, graphs with the greedy and the optimal path, learning curves
(:mod:`~torchrl_grmpn.report.plots.figures`), 2D PRM scenes (:mod:`~torchrl_grmpn.report.plots.prm2d_plot`),
the Baxter arm (:mod:`~torchrl_grmpn.report.plots.baxter_plot`), a dataset's stored scenes
(:mod:`~torchrl_grmpn.report.plots.scenes`) and hidden-cost maps with their routes
(:mod:`~torchrl_grmpn.report.plots.hidden_plot`)."""
