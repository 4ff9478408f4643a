"""Where a sweep's chunks run besides the driver's own threads: spawned worker processes
(``processes``) and a Dask cluster (``dask_cluster``).  They import ``sweeps.grid``'s
chunk evaluation and nothing above the sweep layer."""
