"""``python -m torchrl_grmpn.cli <command> ...`` (e.g. under ``torchrun``): the ``grmpn`` command line."""
import sys

from torchrl_grmpn.cli.main import main

if __name__ == "__main__":
    sys.exit(main())
