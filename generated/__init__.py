"""Generated C filters (do not edit: run make codegen)."""
