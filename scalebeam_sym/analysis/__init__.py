"""What a user asks of one scene: ``run`` (its Result, computed by the scene's load),
exact ``sensitivity`` of its energies, and least-squares ``fitting`` to measured curves
(``fit_data`` reads them).  It may import everything below it (``scene``, ``loads``,
``results``, ``numerics``, ``evaluators``); never sweeps, studies, figures or the CLI."""
