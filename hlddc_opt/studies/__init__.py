"""Programs over many designs: the design catalogue, the sampling-period sweep, parallel maps.

:mod:`.catalogue` names the designs the demo, the sweeps and the benchmarks compare;
:mod:`.sweep` runs them over sampling periods (:func:`hlddc_opt.sampling_sweep`);
:mod:`.parallel` maps tasks over any ``concurrent.futures`` executor (Dask), with progress.
This package ``__init__`` imports nothing.
"""
