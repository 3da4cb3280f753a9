"""The vehicle model, the barrier and its Lie derivatives, written once in CasADi SX."""
