"""Runs of scenes: build the solver from a scene, phases, summaries, outputs, caches."""
