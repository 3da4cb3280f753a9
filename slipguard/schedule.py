"""``python -m slipguard.schedule``: the same as ``slipguard fit-schedule`` (``make schedule``), the
name the committed schedule files' headers give. (The fit, its form and its file are in
slipguard.symbolic.schedule_form, slipguard.symbolic.schedule_fit, slipguard.symbolic.schedule_file.)"""
import importlib as _importlib
import sys

_MODULES = [_importlib.import_module("slipguard." + m) for m in ['symbolic.schedule_form', 'symbolic.schedule_fit', 'symbolic.schedule_file']]


def __getattr__(name):  # forwarding while the house moves
    for module in _MODULES:
        if hasattr(module, name):
            return getattr(module, name)
    raise AttributeError(name)


if __name__ == "__main__":
    from .cli import main

    sys.exit(main(["fit-schedule", *sys.argv[1:]]))
