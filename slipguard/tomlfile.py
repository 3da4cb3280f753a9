"""Forwarding while the house moves: this module now lives in ``slipguard.symbolic.tomlfile``."""
import importlib as _importlib

_m = _importlib.import_module("slipguard.symbolic.tomlfile")


def __getattr__(name):
    return getattr(_m, name)
