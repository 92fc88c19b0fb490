"""Simulation helpers: the `World` (model + data + readout) and physics health checks."""
