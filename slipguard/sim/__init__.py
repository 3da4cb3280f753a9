"""Closed-loop simulation: the simulated car, driver models, the loop, scenarios, metrics."""
