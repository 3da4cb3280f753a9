"""The cffi extension is declared here: setuptools takes cffi_modules only through setup()."""
from setuptools import setup

setup(cffi_modules=["bindings/build_ffi.py:ffibuilder"])
