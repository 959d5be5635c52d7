"""Analytic theory and post-processing of computed fields (numpy only; never imports fem or runs)."""
