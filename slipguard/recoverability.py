"""Forwarding while the house moves: this module now lives in ``slipguard.symbolic.recoverability``."""
import importlib as _importlib

_m = _importlib.import_module("slipguard.symbolic.recoverability")


def __getattr__(name):
    return getattr(_m, name)
