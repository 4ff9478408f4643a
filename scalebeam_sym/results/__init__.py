"""What a computation hands back and how it reaches the user: the :class:`Result` of a run
(curves, scalars, JSON and CSV views), the all-or-nothing writer (``transaction``: one
transaction per command, atomic files, signals) and progress on stderr (``progress``).  It
imports ``errors`` only."""
