"""Arrays in, arrays out, on top of the generated evaluators.

Quadrature rules (``rules/``) apart from the drivers that use them (``quadrature``,
``quadrature_many``), roots (ψ_lock, ψ_e), the geometry stage, load paths in time
(``paths``), a sine load's phase, energies and their gradients, damping measures of a
steady cycle, the modal model of free vibration, decay of a ring-down, and the published
method.  It imports ``errors``, ``symbols`` and ``evaluators`` only: never scenes, loads,
sweeps, stores, results, figures or the CLI.
"""
