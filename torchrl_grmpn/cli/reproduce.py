"""``grmpn reproduce TABLE``: train a paper table's rows and write docs/results.md
(:mod:`torchrl_grmpn.report.paper.reproduce`); ``grmpn reproduce scale`` is ``grmpn scale``, ``grmpn reproduce hidden``
the hidden-cost section (:mod:`torchrl_grmpn.cli.hidden`), ``grmpn reproduce deep`` the learned updates past
their training size (:mod:`torchrl_grmpn.cli.deep`)."""
from __future__ import annotations

from typing import Sequence

from torchrl_grmpn.cli.common import command_parser
from torchrl_grmpn.cli.deep import main as deep_main
from torchrl_grmpn.cli.hidden import main as hidden_main
from torchrl_grmpn.cli.scale import main as scale_main
from torchrl_grmpn.report.paper.reproduce import reproduce
from torchrl_grmpn.report.paper.results import results_markdown
from torchrl_grmpn.report.paper.tables import TABLES

__all__ = ["main"]


def main(argv: Sequence[str]) -> int:
    """``grmpn reproduce TABLE [--quick] [--rows REGEX] [--epochs N] [--patience N] [--workers N] [--fresh]``."""
    if list(argv)[:1] == ["scale"]:  # planning at scale: evaluations of shipped planners, no training
        return scale_main(list(argv)[1:])
    if list(argv)[:1] == ["hidden"]:  # learning costs the graph does not give: its own rows and baselines
        return hidden_main(list(argv)[1:])
    if list(argv)[:1] == ["deep"]:  # the learned updates past their training size: the remedies, one row each
        return deep_main(list(argv)[1:])
    p = command_parser("grmpn reproduce", "Train the rows of one of the paper's tables (skipping finished rows, "
                       "resuming interrupted ones) and write its section of docs/results.md, the paper's numbers "
                       "beside ours; --collect trains nothing and rewrites the section, and the summary table of "
                       "README.md and docs/results.md, from the runs already there.",
                       ["grmpn reproduce table1 --quick", "grmpn reproduce table7 --workers 2",
                        "grmpn reproduce table1 --rows 'GrMPN-GAT-200' --epochs 20",
                        "grmpn reproduce table4 --collect",
                        "grmpn reproduce scale            # planning at scale: see grmpn reproduce scale --help",
                        "grmpn reproduce hidden           # costs the graph does not give: "
                        "see grmpn reproduce hidden --help",
                        "grmpn reproduce deep             # learned updates past their training size: "
                        "see --help there"])
    p.add_argument("table", choices=sorted(TABLES))
    p.add_argument("--quick", action="store_true", help="tiny splits, one epoch, GrMPN rows only")
    p.add_argument("--rows", default=None, metavar="REGEX", help="only rows whose label or preset matches")
    p.add_argument("--epochs", type=int, default=None, help="override the presets' epoch budget")
    p.add_argument("--patience", type=int, default=None, help="override the presets' early-stopping patience")
    p.add_argument("--workers", type=int, default=1, help="processes for dataset generation")
    p.add_argument("--collect", action="store_true", help="train nothing: write the results of the rows already run")
    p.add_argument("--only-done", action="store_true", help="leave the rows without a result out of the tables")
    p.add_argument("--fresh", action="store_true",
                   help="rows without a run directory show as 'not run' (default: they keep what --results shows)")
    p.add_argument("--root", default="runs", help="where runs (checkpoints, metrics.json) go")
    p.add_argument("--data-root", default="data", help="datasets of --quick go under DATA_ROOT/quick")
    p.add_argument("--results", default="docs/results.md", help="markdown file to update ('' for none)")
    p.add_argument("--readme", default="auto",
                   help="README whose summary table to rewrite (default: the README.md above --results' "
                        "directory, when it has the summary markers; '' for none)")
    a = p.parse_args(list(argv))
    done = reproduce(a.table, quick=a.quick, root=a.root, data_root=a.data_root, results=a.results or None,
                     rows_pattern=a.rows, epochs=a.epochs, patience=a.patience, workers=a.workers,
                     collect_only=a.collect, only_done=a.only_done, keep_previous=not a.fresh,
                     readme=a.readme or None)
    print(results_markdown(a.table, done, quick=a.quick, only_done=a.only_done, root=a.root))
    return 0
