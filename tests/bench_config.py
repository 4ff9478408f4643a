"""The smallest benchmark configuration: every section runs, each in well under a second,
so tests of the benchmark's shape and of its files share one setting."""
from scalebeam_sym.benchmark import runner

TINY = runner.Config(quick=True, sweep_points=4, ref_points=2, repeats=1, eval_points=500,
                     eval_ref_points=4, evalf_points=1, map_side=3, map_pointwise=2,
                     gl_orders=(8,), uniform_points=(11,), big_sweep=0, derive=False,
                     cases=("ramp", "sine_cycle"), sweep_side=4, scaling_side=6, executor_side=6,
                     dask_points=0, zarr_points=0, vibration_runs=((1, 1, 1),),
                     backbone_run=(2, 1))
