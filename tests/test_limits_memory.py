"""The one memory rule honours RAM, rlimits and cgroup limits, and every command checks it before it
allocates: a job that does not fit is one line naming the estimate, the limit and what to do,
exit status 2, never a crash of the core or a NumPy allocation error."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from anisoterrain._shared.validate import check_memory, check_threads, cpu_count, memory_limits

GIB = 1 << 30


def _cli(args, *, address_space=None, cwd=None):
    """Run the command line in a subprocess, under an address-space rlimit when given."""

    def limit():
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (address_space, address_space))

    return subprocess.run(
        [sys.executable, "-c", "from anisoterrain.cli import main; main()", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        preexec_fn=limit if address_space else None,
        timeout=120,
    )


def _v2(tmp_path, limit, current):
    (tmp_path / "memory.max").write_text(f"{limit}\n")
    (tmp_path / "memory.current").write_text(f"{current}\n")
    return str(tmp_path)


def test_a_cgroup_v2_limit_is_the_room_it_leaves(tmp_path):
    root = _v2(tmp_path, 3 * GIB, GIB)
    assert ("the memory cgroup limit (" + root + "/memory.max)", 2 * GIB) in memory_limits(root)
    with pytest.raises(MemoryError, match=r"needs about 1\.8 GiB .* 1\.7 GiB can be used \(the memory cgroup"):
        check_memory(1.8 * GIB, "a job", cgroup_root=root)
    check_memory(1.6 * GIB, "a job", cgroup_root=root)  # 0.85 x 2 GiB = 1.7 GiB may be used


def test_a_cgroup_v2_without_limit_and_v1_limits(tmp_path):
    assert all("cgroup" not in what for what, _ in memory_limits(_v2(tmp_path, "max", GIB)))
    v1 = tmp_path / "v1" / "memory"
    v1.mkdir(parents=True)
    (v1 / "memory.limit_in_bytes").write_text(str(GIB))
    (v1 / "memory.usage_in_bytes").write_text(str(GIB // 4))
    assert memory_limits(str(tmp_path / "v1"))[-1][1] == GIB - GIB // 4
    # v1 writes "no limit" as a huge page-rounded number.
    (v1 / "memory.limit_in_bytes").write_text("9223372036854771712")
    assert all("cgroup" not in what for what, _ in memory_limits(str(tmp_path / "v1")))


@pytest.mark.slow
def test_an_address_space_rlimit_is_honoured_in_a_subprocess():
    code = "from anisoterrain._shared.validate import memory_limits; print(dict(memory_limits())['the address-space limit (ulimit -v)'])"

    def limit():
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (4 * GIB, 4 * GIB))

    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, preexec_fn=limit, check=True)
    room = int(out.stdout)
    assert 0 < room < 4 * GIB  # the limit minus what the interpreter already maps


@pytest.mark.slow
def test_generate_under_ulimit_v_refuses_instead_of_aborting(tmp_path):
    # 40000^2 float32 heights are 6 GiB: more than a 4 GB address space, on any machine.
    done = _cli(
        ["generate", "fbs", "--hurst", "0.5", "--size", "40000", "-o", str(tmp_path / "big.tif")],
        address_space=4_000_000 * 1024,
    )
    assert done.returncode == 2, done.stderr
    line = done.stderr.strip().splitlines()[-1]
    assert "40000 x 40000 float32 terrain needs about" in line and "ulimit -v" in line and "--chunk" in line
    assert not (tmp_path / "big.tif").exists()


def _coarse(tmp_path):
    import anisoterrain as at
    from anisoterrain.io import write_dem

    path = tmp_path / "coarse.tif"
    write_dem(path, at.generate(at.FBS(0.5, sigma=5.0), 33, seed=1, pixel_size=30.0))
    return path


@pytest.mark.slow
def test_refine_by_a_huge_factor_is_refused_up_front(tmp_path):
    done = _cli(["refine", str(_coarse(tmp_path)), "--factor", "100000", "-o", str(tmp_path / "fine.tif")])
    assert done.returncode == 2
    assert "factor 100000" in done.stderr and "GiB can be used" in done.stderr and "Traceback" not in done.stderr


@pytest.mark.slow
def test_refine_output_that_does_not_fit_suggests_chunks(tmp_path):
    model = '{"model": "FBS", "hurst": 0.8, "sigma": 2.0}'
    args = ["refine", str(_coarse(tmp_path)), "--factor", "2000", "--model", model, "-o", str(tmp_path / "f.tif")]
    done = _cli(args, address_space=3 * GIB)  # 66000^2 float32 = 16 GiB
    assert done.returncode == 2, done.stderr
    assert "refined DEM needs about" in done.stderr and "--chunk" in done.stderr


def test_a_reader_checks_the_header_before_reading(tmp_path):
    from anisoterrain.io import read_dem

    # A .npy header announcing 200000^2 float64 values (320 GiB) and no data at all.
    path = tmp_path / "huge.npy"
    with open(path, "wb") as handle:
        np.lib.format.write_array_header_1_0(
            handle, {"descr": "<f8", "fortran_order": False, "shape": (200_000, 200_000)}
        )
    with pytest.raises(MemoryError, match=r"reading huge\.npy \(200000 x 200000 values of 8 bytes\) needs about"):
        read_dem(path)


def test_threads_are_capped_with_a_warning():
    bound = 4 * cpu_count()
    with pytest.warns(UserWarning, match=f"using {bound}"):
        assert check_threads(100_000) == bound
    assert check_threads(bound) == bound


@pytest.mark.slow
def test_the_command_line_caps_threads_quickly(tmp_path):
    import time

    start = time.perf_counter()
    done = _cli(
        [
            "generate",
            "fbs",
            "--hurst",
            "0.5",
            "--size",
            "65",
            "--threads",
            "100000",
            "-q",
            "-o",
            str(tmp_path / "t.tif"),
        ]
    )
    assert done.returncode == 0, done.stderr
    assert "--threads 100000 is more than 4 per core" in done.stderr
    assert time.perf_counter() - start < 60  # 100000 threads took minutes


def test_a_huge_thread_count_through_the_api_is_capped_and_changes_nothing():
    import anisoterrain as at

    one = at.generate(at.FBS(0.5), 33, seed=3, threads=1).values
    with pytest.warns(UserWarning, match="more than 4 per core"):
        many = at.generate(at.FBS(0.5), 33, seed=3, threads=10**6).values
    assert np.array_equal(one, many)


@pytest.mark.slow
def test_convert_to_a_huge_size_is_refused_up_front(tmp_path):
    done = _cli(["convert", str(_coarse(tmp_path)), str(tmp_path / "big.tif"), "--size", "1000000"])
    assert done.returncode == 2
    assert "resampling to 1000000 x 1000000 needs about" in done.stderr and "--size" in done.stderr
    assert not (tmp_path / "big.tif").exists()


def test_the_header_check_reads_a_bare_raster_silently(tmp_path):
    import warnings

    import anisoterrain as at
    from anisoterrain.io import write_dem
    from anisoterrain.io._footprint import stored_size

    path = tmp_path / "h.png"
    write_dem(path, at.generate(at.FBS(0.5), 17, seed=1))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no "no geotransform" warning from the header read
        assert stored_size(path) == (17, 17, 2)
