"""The compiled filter: the cffi build script and the thin Python wrapper."""
