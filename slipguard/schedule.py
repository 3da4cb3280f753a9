"""``python -m slipguard.schedule``: the same as ``slipguard fit-schedule`` (``make schedule``), under
the name the committed schedule files' headers give."""
import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main(["fit-schedule", *sys.argv[1:]]))
