"""Numerics on top of the generated evaluators: roots, quadrature, loads, energies, sweeps."""
