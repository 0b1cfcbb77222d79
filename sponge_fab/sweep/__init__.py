"""Sweep room: many designs from one SPEC, and Monte Carlo of fabrication tolerances, on Dask.

* :mod:`~sponge_fab.sweep.spec`: the SPEC (``load_spec``), validated once;
* :mod:`~sponge_fab.sweep.sampling`: grid / random / Latin-hypercube points and their hashes;
* :mod:`~sponge_fab.sweep.evaluate`: what a worker computes for a point (one row per cell);
* :mod:`~sponge_fab.sweep.cluster`: a LocalCluster or an existing Dask cluster;
* :mod:`~sponge_fab.sweep.store`: the output folder (incremental points, parquet/CSV);
* :mod:`~sponge_fab.sweep.run`: ``run_sweep`` (the entry point);
* :mod:`~sponge_fab.sweep.tolerance`: ``tolerance_summary`` (fabrication-error Monte Carlo).

Dask is imported only inside the functions that need it (an optional extra, ``sponge-fab[sweep]``).
"""

from sponge_fab.sweep.run import Progress, SweepResult, run_sweep
from sponge_fab.sweep.spec import SweepSpec, load_spec, spec_from_dict

__all__ = ["Progress", "SweepResult", "SweepSpec", "load_spec", "run_sweep", "spec_from_dict"]
