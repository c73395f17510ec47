"""Scenarios, the world and the simulation loop."""
