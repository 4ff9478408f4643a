"""The ``scalebeam`` command: argument grammar, rendering of errors with flag names,
progress on stderr (``progress``) and one module per subcommand (``commands/``).  It sits
on top and may import anything; only ``scalebeam_sym.__main__`` imports it."""
from .app import console_main, main  # noqa: F401
