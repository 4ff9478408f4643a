"""Studies built from many runs and sweeps: inverse ``design`` (with ``design_spec``, its
constraints and bounds) and the side-by-side ``compare`` of damping mechanisms.  They may
import ``sweep`` and ``analysis`` and everything below; never figures or the CLI."""
