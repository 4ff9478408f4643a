"""Every figure (matplotlib, Agg, no global pyplot state): a run's curves (``base``, with
the shared helpers), damping loops and sweeps, designs, fits, the tornado plot of
sensitivities and the files of a free vibration.  Figures read results; nothing that
computes imports this package."""
