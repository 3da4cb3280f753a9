"""Forwarding while the house moves: this module now lives in ``slipguard.codegen.status``."""
import importlib as _importlib

_m = _importlib.import_module("slipguard.codegen.status")


def __getattr__(name):
    return getattr(_m, name)
