"""The base layer: what every other layer may use, and which imports nothing else of the package.

- ``_core``: the compiled Rust numerics (the ``anisoterrain-core`` crate through its PyO3 bindings);
- ``errors``: the package's one exception type for bad input and bad data;
- ``validate``: the shared input checks, machine limits (memory, CPUs);
- ``options``: the base of the option objects (declared field rules, the object or its keywords);
- ``typing``: the type aliases the annotations share (pixel sizes, windows, dtypes, nets);
- ``directions``: azimuths and bearings, the one angle convention;
- ``dask``: optional Dask detection.
"""
