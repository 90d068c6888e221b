"""Chunked generation on Dask: bit-identical to in-memory generation on any scheduler."""

from __future__ import annotations

import numpy as np
import pytest

import anisoterrain as at

CASES = [
    (at.FBS(0.35), "triangle", {}),
    (at.FBS(0.7), "diamond-square", {"relief": 250.0}),
    (at.CFBS(0.3, 0.6, rho=0.8), "triangle", {}),
    (at.CFBS(0.4, 0.8, azimuth=30), "triangle", {"world_scale": 128, "window": (-40, -70, 190, 260)}),
]


@pytest.mark.parametrize("model, net, extra", CASES)
@pytest.mark.parametrize("scheduler", ["threads", "synchronous"])
def test_dask_equals_in_memory(model, net, extra, scheduler):
    lazy = at.generate_dask(model, (250, 300), chunks=(64, 100), seed=5, net=net, **extra)
    eager = at.generate(model, (250, 300), seed=5, net=net, **extra)
    assert lazy.data.numblocks[0] > 1 and lazy.data.numblocks[1] > 1
    assert lazy.compute(scheduler=scheduler).values.tobytes() == eager.values.tobytes()
    assert lazy.attrs == eager.attrs
    np.testing.assert_array_equal(lazy.x, eager.x)


@pytest.mark.slow
def test_distributed_local_cluster_with_worker_processes():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            for model, net, extra in CASES[1:3]:
                lazy = at.generate_dask(model, (300, 257), chunks=96, seed=9, net=net, scheduler=client, **extra)
                eager = at.generate(model, (300, 257), seed=9, net=net, **extra)
                assert client.compute(lazy.data).result().tobytes() == eager.values.tobytes()


def test_chunked_errors():
    with pytest.raises(ValueError, match="method"):
        at.generate_dask(at.FBS(0.5), 100, chunks=50, seed=0, method="stein")
    with pytest.raises(ValueError, match="chunks"):
        at.generate_dask(at.FBS(0.5), 100, chunks=0, seed=0)
    with pytest.raises(ValueError, match="net"):
        at.generate_dask(at.FBS(0.5), 100, chunks=50, seed=0, net="hex")
    with pytest.raises(ValueError, match="seed"):
        at.generate_dask(at.FBS(0.5), 100, chunks=50, seed=-3)


def test_memory_check_refuses_and_suggests_chunks(monkeypatch):
    import importlib

    gen = importlib.import_module("anisoterrain._validate")

    monkeypatch.setattr(gen, "memory_limits", lambda *root: [("the memory available now", 10**6)])
    with pytest.raises(MemoryError, match="chunk"):
        at.generate(at.FBS(0.5), 2000, seed=0)


@pytest.mark.parametrize("scheduler", ["threads", "synchronous"])
@pytest.mark.parametrize("stream", [1, 2])
def test_streamed_zarr_equals_in_memory(tmp_path, scheduler, stream):
    # "threads" computes each batch as one window of a row of chunks on the core's threads;
    # other schedulers compute the Dask blocks: both give generate()'s bits, relief included.
    from anisoterrain.generation.chunked import write_chunked
    from anisoterrain.io import read_dem

    out = tmp_path / "streamed.zarr"
    how = dict(seed=4, relief=100.0, stream=stream)
    write_chunked(at.FBS(0.6), (300, 517), out, chunks=(128, 96), scheduler=scheduler, progress=False, **how)
    np.testing.assert_array_equal(read_dem(out).values, at.generate(at.FBS(0.6), (300, 517), **how).values)
