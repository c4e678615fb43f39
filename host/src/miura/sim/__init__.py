"""Simulated rig: bus servos (ZP, STS), origami plant, objects, and the drivers that run it."""
