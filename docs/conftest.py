"""Doctest collection of the documentation pages: pages that need an optional extra are skipped without it."""

from importlib.util import find_spec

# the "Scaling out" page starts a Dask LocalCluster (the ``dask`` extra)
collect_ignore = [] if find_spec("distributed") else ["guide/scaling.rst"]
