"""Sweeps over grids of scene values: axes and the points of a block (``sweep``), the chunk
plan (``chunks``), the run into a sink (``driver``), size checks before work (``sizes``),
executors on processes and on Dask (``executors/``) and labelled stores (``stores``:
xarray, Zarr chunk by chunk, NetCDF, npz).  It may import ``analysis`` and everything
below it; never studies, figures or the CLI."""
