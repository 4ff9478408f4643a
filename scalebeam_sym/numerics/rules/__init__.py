"""Quadrature rules: nodes and weights only (the drivers live in ``numerics.quadrature``,
and derive prints the same numbers into the C panel kernels).  Imports nothing."""
