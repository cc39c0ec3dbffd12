"""torchrl_grmpn: Graph-based Motion Planning Networks and their baselines as TorchRL components."""
import logging

from torchrl_grmpn import graphs

__version__ = "0.1.0"
logging.getLogger(__name__).addHandler(logging.NullHandler())

__all__ = ["graphs", "__version__"]
