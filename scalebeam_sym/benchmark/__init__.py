"""Accuracy-against-time benchmark (``scalebeam bench``): cases, methods, timing, the
50-digit references of integrated quantities, and the report.  It may import every layer
below the CLI; only the ``bench`` command imports it."""
