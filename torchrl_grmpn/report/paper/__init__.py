"""The paper pipeline: the rows of the paper's tables and their numbers (:mod:`~torchrl_grmpn.report.paper.tables`),
our recipes (:mod:`~torchrl_grmpn.report.paper.recipes`), the presets' YAML writer
(:mod:`~torchrl_grmpn.report.paper.presets`), a row's run (:mod:`~torchrl_grmpn.report.paper.runs`), training a
table (:mod:`~torchrl_grmpn.report.paper.reproduce`), the results pages (:mod:`~torchrl_grmpn.report.paper.results`
renders, :mod:`~torchrl_grmpn.report.paper.merge` keeps old cells, :mod:`~torchrl_grmpn.report.paper.summary`
writes README's summary) and shipping a row's model (:mod:`~torchrl_grmpn.report.paper.ship`)."""
