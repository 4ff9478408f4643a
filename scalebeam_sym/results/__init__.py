"""What a computation hands back and how it reaches the user: the :class:`Result` of a run
(curves, scalars, JSON and CSV views), the ``schema`` of a load's named results (the run's
scalars and the sweep's columns are its two views), the all-or-nothing writer (``transaction``: one
transaction per command, atomic files, signals) and progress on stderr (``progress``).  It
imports ``errors`` only."""
