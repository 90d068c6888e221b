"""``anisoterrain sample``: the real DEMs that installed packages ship, written as they are."""

import numpy as np
import pytest


def test_jacksboro_sample_is_matplotlibs_file(tmp_path):
    from matplotlib import cbook

    from anisoterrain.cli import main
    from anisoterrain.io import read_dem

    out = tmp_path / "jacksboro.tif"
    with pytest.raises(SystemExit) as done:
        main(["sample", "jacksboro", "-o", str(out)])
    assert done.value.code == 0
    dem = read_dem(out)
    data = cbook.get_sample_data("jacksboro_fault_dem.npz")
    # the npz is stored north-up; read_dem gives rows with y increasing
    np.testing.assert_array_equal(dem.values[::-1], np.asarray(data["elevation"], dtype=np.float32))
    assert dem.attrs["crs"] == "EPSG:4326"
    west, north = float(data["xmin"]), max(float(data["ymin"]), float(data["ymax"]))
    assert dem.x.values[0] == pytest.approx(west + float(data["dx"]) / 2, abs=1e-9)
    assert dem.y.values[-1] == pytest.approx(north - float(data["dy"]) / 2, abs=1e-9)


def test_lidar_sample_is_the_packages_file(tmp_path):
    import sys
    from pathlib import Path

    from anisoterrain.io import read_dem
    from anisoterrain.io.samples import read_sample

    sys.path.insert(0, str(Path(__file__).parent))
    from real_dems import lidar_dem_path

    ours, theirs = read_sample("lidar"), read_dem(lidar_dem_path())
    np.testing.assert_array_equal(ours.values, theirs.values)
    assert ours.attrs["crs"] == "EPSG:26915"


def test_bad_name_and_missing_output_are_one_line(tmp_path, capsys):
    from anisoterrain.cli import main
    from anisoterrain.io.samples import sample_path

    for argv in (["sample", "nowhere", "-o", str(tmp_path / "x.tif")], ["sample", "jacksboro"]):
        with pytest.raises(SystemExit) as done:
            main(argv)
        assert done.value.code == 2
        assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert not (tmp_path / "x.tif").exists()
    with pytest.raises(ValueError, match="name must be one of"):
        sample_path("nowhere")


def test_an_existing_output_needs_force(tmp_path, capsys):
    from anisoterrain.cli import main

    out = tmp_path / "jacksboro.tif"
    out.write_bytes(b"old")
    with pytest.raises(SystemExit) as done:
        main(["sample", "jacksboro", "-o", str(out)])
    assert done.value.code == 2 and "exists" in capsys.readouterr().err
    assert out.read_bytes() == b"old"
    with pytest.raises(SystemExit) as done:
        main(["sample", "jacksboro", "-o", str(out), "--force"])
    assert done.value.code == 0 and out.read_bytes() != b"old"


def test_topobathy_sample_lies_on_matplotlibs_nodes(tmp_path):
    """The written file's nodes, taken back from Web Mercator to degrees by the inverse spherical Mercator
    (lat = 2 atan(exp(y / R)) - pi / 2), are the npz's longitudes and latitudes within a few meters (its
    float32 degrees), and the heights are the npz's."""
    from matplotlib import cbook

    from anisoterrain.cli import main
    from anisoterrain.io import read_dem

    out = tmp_path / "topobathy.tif"
    with pytest.raises(SystemExit) as done:
        main(["sample", "topobathy", "-o", str(out)])
    assert done.value.code == 0
    dem, data = read_dem(out), cbook.get_sample_data("topobathy.npz")
    radius = 6378137.0
    lat = np.degrees(2 * np.arctan(np.exp(dem.y.values / radius)) - np.pi / 2)
    lon = np.degrees(dem.x.values / radius) % 360.0
    metres_per_degree = np.pi * radius / 180
    assert np.abs(lat - data["latitude"]).max() * metres_per_degree < 10.0
    assert np.abs(lon - data["longitude"]).max() * metres_per_degree * np.cos(np.radians(49.0)) < 10.0
    np.testing.assert_array_equal(dem.values, np.asarray(data["topo"], dtype=np.float32))
    assert dem.attrs["crs"] == "EPSG:3857"


def test_carrizo_sample_is_scarplets_file(tmp_path):
    """2 m pixels, no CRS in the file (the command says so), the heights as stored."""
    from click.testing import CliRunner

    from anisoterrain.cli import cli
    from anisoterrain.io import read_dem
    from anisoterrain.io.samples import sample_path

    out = tmp_path / "carrizo.tif"
    result = CliRunner().invoke(cli, ["sample", "carrizo", "-o", str(out)])
    assert result.exit_code == 0 and "900 x 505, no CRS" in result.output, result.output
    ours, theirs = read_dem(out), read_dem(sample_path("carrizo"))
    np.testing.assert_array_equal(ours.values, theirs.values)
    assert ours.attrs["pixel_size"] == 2.0
