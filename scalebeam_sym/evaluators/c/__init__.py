"""The C backend: time-limited builds into a verified cache (``build``), the ctypes binding
(``bind``), the one load path with its self-test (``load``, ``selftest``), and the turns
that hand Python between a sweep's threads around a C call (``turns``).  It imports only
``errors``, ``symbols`` and ``package_files`` from the package.
"""
