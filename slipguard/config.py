"""Forwarding while the house moves: this module now lives in ``slipguard.vehicles.config``."""
import importlib as _importlib

_m = _importlib.import_module("slipguard.vehicles.config")


def __getattr__(name):
    return getattr(_m, name)
