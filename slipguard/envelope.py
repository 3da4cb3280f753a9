"""``python -m slipguard.envelope``: the same as ``slipguard fit-envelope`` (``make envelope``), the
name the committed envelope files' headers give. (The fit, its form and its file are in
slipguard.symbolic.envelope_fit, slipguard.symbolic.envelope_file, slipguard.envelope_sweep.)"""
import importlib as _importlib
import sys

_MODULES = [_importlib.import_module("slipguard." + m) for m in ['symbolic.envelope_fit', 'symbolic.envelope_file', 'envelope_sweep']]


def __getattr__(name):  # forwarding while the house moves
    for module in _MODULES:
        if hasattr(module, name):
            return getattr(module, name)
    raise AttributeError(name)


if __name__ == "__main__":
    from .cli import main

    sys.exit(main(["fit-envelope", *sys.argv[1:]]))
