"""The vehicles layer, the pipeline's first: vehicle files (``*.toml``, shipped with the package)
and their reader, ``slipguard.vehicles.config``. Nothing here imports another slipguard layer."""
