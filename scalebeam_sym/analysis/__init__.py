"""What a user asks of one scene: ``run`` (the Result of a ramp, a sine or a free
vibration), its hysteresis ``loop``, the ``ringdown`` and ``free_vibration`` result,
exact ``sensitivity`` of its energies, and least-squares ``fitting`` to measured curves
(``fit_data`` reads them).  It may import everything below it (``scene``, ``loads``,
``results``, ``numerics``, ``evaluators``); never sweeps, studies, figures or the CLI."""
