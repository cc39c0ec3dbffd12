"""pytest set-up shared by the test suite and the doctests of the package."""
import os

import torch

# `make test` runs two xdist workers on two cores: one intra-op thread each avoids oversubscription,
# which slows the many small tensor ops of graph planners down several times.
if os.environ.get("PYTEST_XDIST_WORKER"):
    torch.set_num_threads(1)
os.environ.setdefault("MPLBACKEND", "Agg")
