"""Running many postures or many cells: chunked batches with bounded memory
(:mod:`mera.compute.batch`), worker threads (:mod:`mera.compute.threads`), forked processes
(:mod:`mera.compute.forked`; :mod:`mera.compute.forkserver`, a warm process that forks one per
task) and Dask clusters (:mod:`mera.compute.distributed`, the optional ``dask`` extra)."""
