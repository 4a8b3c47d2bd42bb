"""Running many postures or many cells: chunked batches with bounded memory
(:mod:`mera.compute.batch`), worker threads (:mod:`mera.compute.threads`) and Dask clusters
(:mod:`mera.compute.distributed`, the optional ``dask`` extra)."""
