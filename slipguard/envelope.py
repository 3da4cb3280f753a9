"""``python -m slipguard.envelope``: the same as ``slipguard fit-envelope`` (``make envelope``), under
the name the committed envelope files' headers give."""
import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main(["fit-envelope", *sys.argv[1:]]))
