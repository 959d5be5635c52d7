"""Paths, provenance and atomic I/O: imports nothing else of the model."""
