"""The finite-element solver: quadrature state, problem, Newton, continuation, load stepping (dolfinx)."""
