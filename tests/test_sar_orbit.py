"""SAR from an orbit on the WGS84 ellipsoid: orbits and their files, zero-Doppler geometry checked
against sarsen on a real DEM, masks against analytic ridges, radiometry and geocoding.

Expectations come from theory (the circular orbit's construction, the ridge geometry derived in
docs/sar.md, a flat surface's gamma area dx dy cos(incidence)) or from sarsen 0.9.6 given the same
state vectors; never from this module's own output.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from anisoterrain import AnisoterrainError
from anisoterrain.sar import Surface
from anisoterrain.sar.orbit import (
    EARTH_ROTATION,
    GM,
    Orbit,
    circular_orbit,
    enu_basis,
    geodetic_to_ecef,
    read_orbit,
    write_orbit,
)
from anisoterrain.sar.orbital import geocode, orbit_geometry, orbit_image

PLACE = (10.0, 45.0)
UNIFORM = Surface("cosine", {"k": 1.0, "n": 1.0})  # sigma0 A = A cos(theta_loc) = gamma area: gamma0 = 1


def local_dem(z, spacing):
    """A DataArray without CRS, y increasing northward, laid around PLACE."""
    rows, cols = z.shape
    return xr.DataArray(
        z, dims=("y", "x"), coords={"y": np.arange(rows) * spacing[1], "x": np.arange(cols) * spacing[0]}
    )


def test_circular_orbit_meets_its_definition():
    centre = (12.5, 41.9, 100.0)
    o = circular_orbit(centre, altitude=693e3, incidence=35.0, heading=350.0, look_side="right")
    c = geodetic_to_ecef(*centre)
    assert abs(o.zero_doppler(c, 3.0)) < 1e-6  # the scene centre at zero Doppler at the epoch
    p, v, _ = (s[0] for s in o.states([0.0]))
    east, north, up = enu_basis(centre[0], centre[1])
    d = (p - c) / np.linalg.norm(p - c)
    assert math.degrees(math.acos(d @ up)) == pytest.approx(35.0, abs=1e-9)
    # seen from the centre the sensor lies opposite the look azimuth 10 (heading 350, right-looking)
    assert math.degrees(math.atan2(-d @ north, -d @ east)) == pytest.approx(10.0, abs=1e-9)
    radius = np.linalg.norm(geodetic_to_ecef(centre[0], centre[1], 0.0)) + 693e3
    assert np.linalg.norm(o.positions, axis=1) == pytest.approx(radius, rel=1e-12)
    inertial = v + np.cross([0, 0, EARTH_ROTATION], p)
    assert np.linalg.norm(inertial) == pytest.approx(math.sqrt(GM / radius), rel=1e-12)
    left = circular_orbit(centre, altitude=693e3, incidence=35.0, heading=350.0, look_side="left")
    assert np.linalg.norm(left.positions[6] - p) > 900e3  # the other side of the track


def test_hermite_interpolation_between_vectors_follows_the_orbit():
    dense = circular_orbit((0.0, 30.0, 0.0), altitude=700e3, incidence=30.0, step=1.0)
    sparse = circular_orbit((0.0, 30.0, 0.0), altitude=700e3, incidence=30.0, step=10.0)
    p, v, _ = sparse.states(dense.times)
    # h^4 |p''''| / 384 with |p''''| = r n^4 ~ 7.1e6 (1.06e-3)^4: 2.3e-4 m at h = 10 s
    assert np.abs(p - dense.positions).max() < 3e-4
    assert np.abs(v - dense.velocities).max() < 1e-4


@pytest.mark.parametrize("suffix", [".csv", ".json", ".EOF"])
def test_orbit_files_round_trip(tmp_path, suffix):
    o = circular_orbit((12.5, 41.9, 0.0), altitude=693e3, incidence=35.0, heading=190.0, epoch="2023-05-01T05:06:07")
    path = write_orbit(tmp_path / f"orbit{suffix}", o)
    back = read_orbit(path)
    assert back.epoch == o.epoch - np.timedelta64(60, "s")  # the first vector's time
    assert np.abs(back.positions - o.positions).max() < 1e-6
    assert np.abs(back.velocities - o.velocities).max() < 1e-6
    assert np.allclose(back.times - back.times[0], o.times - o.times[0], atol=1e-6)
    with pytest.raises(FileExistsError):
        write_orbit(path, o)


def test_bad_orbits_are_clear_errors(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("time_utc,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s\n2024-01-01T00:00:00,1,2,3,4,5,6\n")
    with pytest.raises(AnisoterrainError, match="at least 2 state vectors"):
        read_orbit(bad)
    with pytest.raises(AnisoterrainError, match="strictly increasing"):
        Orbit(np.datetime64("2024-01-01", "ns"), [0.0, 0.0], np.ones((2, 3)), np.ones((2, 3)))
    with pytest.raises(AnisoterrainError, match="orbit must be a"):
        read_orbit(tmp_path / "orbit.txt")
    far = circular_orbit((100.0, -30.0, 0.0), altitude=700e3, incidence=30.0)
    with pytest.raises(AnisoterrainError, match="must cover the scene"):
        orbit_geometry(local_dem(np.zeros((8, 8)), (10.0, 10.0)), far, place=PLACE)


def ridge_rows(y, crest, height, front, back):
    return np.maximum(
        0.0,
        np.where(
            y < crest,
            height - (crest - y) * math.tan(math.radians(front)),
            height - (y - crest) * math.tan(math.radians(back)),
        ),
    )


def test_masks_follow_the_analytic_ridge_rules():
    """Ridges across the range (docs/sar.md, "Masks"): a sensor to the south looking north at
    incidence theta; a ridge of height H with a front slope alpha facing it and a back slope beta.
    With d measured from the crest toward far range: the front face and the flat ground back to
    d = -H/tan(alpha) - H (cot(theta) - cot(alpha)) lie over when alpha > theta; the back slope
    shares the front face's ranges (layover and shadow) while (H/tan(alpha) + d) sin(theta) <=
    (H - d tan(beta)) cos(theta); beyond, to d = H tan(theta), it is shadow when beta > 90 - theta;
    a ridge with alpha < theta and beta < 90 - theta has no mask at all."""
    dy, height = 5.0, 500.0
    y = np.arange(1000) * dy
    z = ridge_rows(y, 1500.0, height, 50.0, 65.0) + ridge_rows(y, 3500.0, height, 20.0, 30.0)
    dem = local_dem(np.repeat(z[:, None], 12, axis=1), (5.0, dy))
    orbit = circular_orbit((*PLACE, 150.0), altitude=700e3, incidence=35.0, look_azimuth=90.0)
    geo = orbit_geometry(dem, orbit, place=PLACE)
    mask = geo["mask"].values[:, 6]
    theta = math.radians(float(np.median(geo.incidence.values)))
    cot = 1 / math.tan(theta)
    d = y - 1500.0
    a, b = math.radians(50.0), math.radians(65.0)
    fore = -height / math.tan(a) - height * (cot - 1 / math.tan(a))
    both_end = (height * math.cos(theta) - height / math.tan(a) * math.sin(theta)) / (
        math.sin(theta) + math.tan(b) * math.cos(theta)
    )
    shadow_end = height * math.tan(theta)
    margin = 3 * dy
    zones = [
        ((fore + margin, -margin), 1),
        ((margin, both_end - margin), 3),
        ((both_end + margin, shadow_end - margin), 2),
        ((shadow_end + margin, 1500.0 - 600.0), 0),
        ((-1500.0 + margin, fore - margin), 0),
        ((2000.0 - 500.0 + margin, 2000.0 + 1200.0), 0),  # around the gentle ridge at d = 2000
    ]
    for (lo, hi), code in zones:
        inside = (d > lo) & (d < hi)
        assert inside.sum() >= 3, (lo, hi)
        assert (mask[inside] == code).all(), (lo, hi, code, np.unique(mask[inside]))


def test_flat_ground_has_the_flat_earth_gamma_area_and_gamma0_one():
    dem = local_dem(np.full((120, 100), 50.0), (10.0, 10.0))
    orbit = circular_orbit((*PLACE, 50.0), altitude=700e3, incidence=40.0, heading=350.0)
    ground, radar = orbit_image(dem, orbit, surface=UNIFORM, place=PLACE)
    inner = (slice(5, -5), slice(5, -5))
    theta = np.radians(ground.incidence.values[inner])
    # a facet of 10 m x 10 m (aeqd keeps distances from the centre: within 1e-5 here) seen at theta
    assert ground.gamma_area.values[inner] == pytest.approx(100 * np.cos(theta), rel=1e-4)
    assert ground.incidence.values[60, 50] == pytest.approx(40.0, abs=0.05)
    assert (ground["mask"].values == 0).all()
    # the simulated area of a cell over its beta area is cot(theta) on flat ground, averaged over
    # the cells (single cells alternate with how many nodes fall in them)
    assert float(np.mean(ground.simulated_area.values[inner] * np.tan(theta))) == pytest.approx(1.0, abs=0.01)
    assert float(np.mean(ground.gamma0.values[inner])) == pytest.approx(1.0, abs=0.01)
    assert radar.beta0.attrs["units"] == "1" and ground.slant_range.attrs["units"] == "m"
    assert "ellipsoidal" in ground.attrs["height_reference"]


def test_flattening_inverts_a_uniform_gamma0_and_is_nan_below_the_threshold():
    rng_free = np.add.outer(np.sin(np.arange(90) / 4.0), np.cos(np.arange(80) / 5.0)) * 400.0  # steep hills
    dem = local_dem(rng_free, (20.0, 20.0))
    orbit = circular_orbit((*PLACE, 0.0), altitude=700e3, incidence=35.0, look_azimuth=90.0)
    ground, _ = orbit_image(dem, orbit, surface=UNIFORM, place=PLACE)
    flat = ground.gamma0_flat.values
    cot = 1 / np.tan(np.radians(ground.incidence.values))
    undefined = ground.simulated_area.values < 0.05 * cot
    assert undefined.any() and (~undefined).any()
    assert np.isnan(flat[undefined]).all()
    # beta0 and the simulated area are the same sums here: gamma0_flat = 1 wherever defined
    assert flat[~undefined] == pytest.approx(1.0, abs=1e-9)


def test_geocoding_is_exact_for_a_linear_radar_image_and_the_lookup_tables_agree():
    z = np.add.outer(np.linspace(0, 60, 70), np.linspace(0, 30, 60))
    dem = local_dem(z, (15.0, 15.0))
    orbit = circular_orbit((*PLACE, 50.0), altitude=700e3, incidence=38.0, heading=190.0)
    ground, radar = orbit_image(dem, orbit, place=PLACE)
    lines, samples = np.indices(radar.beta0.shape, dtype=np.float64)
    back = geocode(3.0 * lines + 0.5 * samples, ground).values
    assert back == pytest.approx(3.0 * ground.radar_line.values + 0.5 * ground.radar_sample.values, abs=1e-9)
    # beta0 on the DEM's grid is the geocoded radar image
    assert geocode(radar.beta0, ground).values == pytest.approx(ground.beta0.values, rel=1e-12, nan_ok=True)
    # the radar -> DEM table, geocoded back, lands within a node of every node
    rows = geocode(radar.dem_row.fillna(-1e9), ground).values
    inner = (slice(3, -3), slice(3, -3))
    assert np.abs(rows - np.indices(z.shape)[0])[inner].max() < 1.0


@pytest.mark.slow
def test_matches_sarsen_on_the_grand_canyon():
    """Slant range within 1 cm, zero-Doppler time within 10 us, gamma area within 1 %, beta0 of a
    uniform gamma0 surface within 0.1 dB, against sarsen 0.9.6 given the same state vectors (its
    orbit is a degree-5 polynomial fit to them, ours a Hermite curve through them)."""
    import rioxarray  # noqa: F401  (sarsen needs the .rio accessor)
    from real_dems import grand_canyon_utm
    from sarsen import geocoding, radiometry, scene
    from sarsen import orbit as sarsen_orbit

    from anisoterrain.grid import as_grid

    grid = as_grid(grand_canyon_utm())
    orbit = circular_orbit((-113.027, 36.174, 1556.0), altitude=693e3, incidence=38.0, heading=350.0)
    ground, _ = orbit_image(grid, orbit, surface=UNIFORM, spread="box")
    dem = xr.DataArray(grid.heights.astype(np.float64), dims=("y", "x"), coords={"y": grid.y, "x": grid.x})
    dem_ecef = scene.convert_to_dem_ecef(dem.rio.write_crs(grid.crs), source_crs=grid.crs)
    position = xr.DataArray(
        orbit.positions, dims=("azimuth_time", "axis"), coords={"azimuth_time": orbit.utc_times, "axis": [0, 1, 2]}
    )
    fit = sarsen_orbit.OrbitPolyfitInterpolator.from_position(position, epoch=orbit.epoch)
    # sarsen's default stops at 1 m from the zero-Doppler plane (133 us): ask for 10 um
    acq = geocoding.backward_geocode(dem_ecef, fit, 0.0, method="newton", maxiter=30, zero_doppler_distance=1e-5)
    slant = np.sqrt((acq.dem_distance**2).sum("axis"))
    time = ((acq.azimuth_time - orbit.epoch) / np.timedelta64(1, "ns")).values * 1e-9
    ok = np.isfinite(grid.heights)
    assert np.abs(ground.slant_range.values - slant.values)[ok].max() < 0.01
    assert np.abs(ground.azimuth_time.values - time)[ok].max() < 10e-6
    gamma_da = radiometry.compute_gamma_area(dem_ecef, acq.dem_distance / slant)
    gamma = gamma_da.values
    both = np.isfinite(ground.gamma_area.values) & (gamma > 0)
    assert both.mean() > 0.9
    assert np.abs(ground.gamma_area.values[both] / gamma[both] - 1).max() < 0.01
    a = ground.attrs
    c = 299792458.0
    coords = xr.Dataset({"azimuth_time": acq.azimuth_time, "slant_range_time": 2 * slant / c, "gamma_area": gamma_da})
    simulated = radiometry.gamma_weights_bilinear(
        coords,
        slant_range_time0=2 * a["radar_slant_range0_m"] / c,
        azimuth_time0=orbit.utc(a["radar_azimuth_time0_s"]),
        slant_range_time_interval_s=2 * a["radar_range_spacing_m"] / c,
        azimuth_time_interval_s=a["radar_azimuth_interval_s"],
        slant_range_spacing_m=a["radar_range_spacing_m"],
        azimuth_spacing_m=a["radar_reference_area_m2"] / a["radar_range_spacing_m"],
    ).values
    # nodes whose 3 x 3 neighbourhood is complete (sarsen counts a NaN facet as 0, we skip it)
    from scipy.ndimage import minimum_filter

    complete = minimum_filter(np.isfinite(grid.heights).astype(np.uint8), size=5, mode="constant") > 0
    # and whose radar cell holds no node within 1e-3 cell of a cell border: there the 1 us between the
    # two zero-Doppler times (1e-4 of a line) may put the node in the neighbouring cell
    line, sample = ground.radar_line.values, ground.radar_sample.values
    cell = np.floor(line) * a["radar_samples"] + np.floor(sample)
    eps = 1e-3
    edge = (np.abs(line - np.round(line)) < eps) | (np.abs(sample - np.round(sample)) < eps)
    shaken = [
        np.floor(line[edge] + dl) * a["radar_samples"] + np.floor(sample[edge] + ds)
        for dl in (-eps, eps)
        for ds in (-eps, eps)
    ]
    use = complete & (simulated > 0) & ~np.isin(cell, np.concatenate(shaken))
    assert use.mean() > 0.85
    db = 10 * np.log10(ground.beta0.values[use] / simulated[use])
    assert np.abs(db).max() < 0.1


def hills(rows=100, cols=90, spacing=30.0, relief=300.0):
    """Smooth hills without steep faces (a sum of sines), heights 0 to ``relief`` m."""
    y, x = np.mgrid[0:rows, 0:cols] * spacing
    z = np.sin(x / 700.0) * np.cos(y / 500.0) + 0.5 * np.sin((x + y) / 300.0)
    return local_dem(relief * (z - z.min()) / np.ptp(z), (spacing, spacing))


def insar_pair(perpendicular=150.0):
    from anisoterrain.sar.insar import baseline_orbit

    orbit = circular_orbit((*PLACE, 150.0), altitude=693e3, incidence=38.0, heading=350.0)
    return orbit, baseline_orbit(orbit, geodetic_to_ecef(*PLACE, 150.0), perpendicular)


def test_baseline_orbit_has_the_asked_perpendicular_baseline():
    orbit, second = insar_pair(150.0)
    c = geodetic_to_ecef(*PLACE, 150.0)
    p1 = orbit.states([orbit.zero_doppler(c)])[0][0]
    p2 = second.states([second.zero_doppler(c)])[0][0]
    los = (p1 - c) / np.linalg.norm(p1 - c)
    b = p2 - p1
    assert abs(b @ los) < 1e-3 and np.linalg.norm(b) == pytest.approx(150.0, rel=1e-6)


def test_interferogram_phase_baseline_and_coherence_follow_the_formulas():
    from anisoterrain.sar.insar import interferogram

    dem = hills()
    orbit, second = insar_pair(150.0)
    ifg = interferogram(dem, orbit, second, place=PLACE, days=0.0)
    h = dem.values
    ha = ifg.height_of_ambiguity.values
    r = ifg.slant_range.values
    theta = np.radians(orbit_geometry(dem, orbit, place=PLACE).incidence.values)
    assert ifg.perpendicular_baseline.values == pytest.approx(150.0, rel=0.01)
    # the classic height of ambiguity lambda R sin(theta) / (2 B_perp) (Hanssen 2001, eq. 2.5.11)
    assert ha == pytest.approx(0.05546576 * r * np.sin(theta) / 300.0, rel=0.01)
    # the exact (noise-free) topographic phase against the first-order law -2 pi h / h_a
    cycles = (ifg.phase_unwrapped.values - ifg.phase_wrapped.values) / (2 * np.pi)  # wrapped = unwrapped mod 2 pi
    assert np.abs(cycles - np.round(cycles)).max() < 1e-9
    assert np.abs(ifg.phase_wrapped.values).max() <= np.pi
    high = h > 100
    noisy_topo = ifg.phase_topo.values[high]
    ratio = np.median(-noisy_topo * ha[high] / (2 * np.pi * h[high]))
    assert ratio == pytest.approx(1.0, abs=0.01)
    # geometric decorrelation on the facets: 1 - c B_perp / (lambda R tan(theta_loc) B_r) (Gatelli et al. 1994)
    local = np.radians(orbit_geometry(dem, orbit, place=PLACE).local_incidence.values)
    expected = 1 - 299792458.0 * 150.0 / (0.05546576 * r * np.tan(local) * 56.5e6)
    assert ifg.coherence_geometric.values == pytest.approx(expected, abs=1e-3)
    assert ifg.attrs["coherence_temporal"] == 1.0


def test_inversion_recovers_the_dem_within_a_tenth_of_the_height_of_ambiguity():
    from anisoterrain.sar.insar import interferogram, invert_heights

    dem = hills(relief=600.0)
    orbit, second = insar_pair(150.0)
    ifg = interferogram(dem, orbit, second, place=PLACE, days=1.0, tau_days=100.0, looks=16, seed=3)
    heights = invert_heights(ifg, dem, orbit, second, place=PLACE)
    high = ifg.coherence.values > 0.85
    assert high.mean() > 0.2
    error = np.abs(heights - dem.values)[high] / ifg.height_of_ambiguity.values[high]
    assert error.max() < 0.1


def utm_dem(tmp_path, z, spacing=30.0):
    """``z`` as a GeoTIFF in UTM zone 32N around (9 E, 45 N)."""
    from anisoterrain.io import write_dem

    rows, cols = z.shape
    da = xr.DataArray(
        z.astype(np.float32),
        dims=("y", "x"),
        coords={"y": 4984000.0 + np.arange(rows) * spacing, "x": 500000.0 + np.arange(cols) * spacing},
        attrs={"crs": "EPSG:32632", "pixel_size": [spacing, spacing]},
    )
    return write_dem(tmp_path / "dem.tif", da)


def cli_run(args, capsys):
    """Run the command line as the shell does: (exit code, stdout + stderr)."""
    from anisoterrain.cli import main

    with pytest.raises(SystemExit) as done:
        main([str(a) for a in args])
    captured = capsys.readouterr()
    return done.value.code, captured.out + captured.err


def test_sar_orbit_command_writes_layers_with_units_and_its_orbit(tmp_path):
    import rasterio
    from click.testing import CliRunner

    from anisoterrain.cli import cli

    dem = utm_dem(tmp_path, hills().values)
    run = CliRunner().invoke(
        cli,
        [
            "sar",
            str(dem),
            "-o",
            str(tmp_path / "s.tif"),
            "--orbit",
            "circular",
            "--heading",
            "190",
            "--incidence",
            "40",
            "--radar",
            str(tmp_path / "r.nc"),
            "--write-orbit",
            str(tmp_path / "o.EOF"),
            "-q",
        ],
    )
    assert run.exit_code == 0, run.output
    with rasterio.open(tmp_path / "s.tif") as f:
        units = dict(zip(f.descriptions, f.units))
        assert f.crs.to_epsg() == 32632
    assert units["slant_range"] == "m" and units["azimuth_time"] == "s" and units["gamma_area"] == "m2"
    assert units["incidence"] == "degree" and units["gamma0_flat"] == "1"
    assert {"gamma0_flat", "mask", "radar_line"} <= set(units)
    radar = xr.open_dataset(tmp_path / "r.nc")
    assert radar.beta0.dims == ("line", "sample") and radar.slant_range.attrs["units"] == "m"
    again = CliRunner().invoke(
        cli, ["sar", str(dem), "-o", str(tmp_path / "t.nc"), "--orbit", str(tmp_path / "o.EOF"), "-q"]
    )
    assert again.exit_code == 0, again.output
    nc = xr.open_dataset(tmp_path / "t.nc")
    assert nc.gamma0_flat.attrs["grid_mapping"] == "spatial_ref" and "crs_wkt" in nc.spatial_ref.attrs
    run = CliRunner().invoke(
        cli,
        [
            "sar",
            str(dem),
            "-o",
            str(tmp_path / "c.nc"),
            "--orbit",
            "circular",
            "--heading",
            "190",
            "--incidence",
            "40",
            "-q",
        ],
    )
    assert run.exit_code == 0, run.output
    first = xr.open_dataset(tmp_path / "c.nc").slant_range.values  # NetCDF keeps float64 (GeoTIFF: float32)
    assert np.nanmax(np.abs(nc.slant_range.values - first)) < 0.01  # the EOF file keeps the orbit to 1 cm


def test_sar_orbit_command_refuses_what_it_cannot_do(tmp_path, capsys):
    dem = utm_dem(tmp_path, np.zeros((20, 20)))
    code, text = cli_run(["sar", dem, "-o", tmp_path / "s.png", "--orbit", "circular"], capsys)
    assert code == 2 and "must be .tif or .nc" in text
    code, text = cli_run(["sar", dem, "-o", tmp_path / "s.tif", "--orbit", tmp_path / "no.EOF"], capsys)
    assert code == 2 and "existing file" in text and len(text.strip().splitlines()) == 1
    assert not (tmp_path / "s.tif").exists()


def test_insar_command_writes_the_pair_and_inverts_it(tmp_path, capsys):
    import rasterio
    from click.testing import CliRunner

    from anisoterrain.cli import cli

    z = hills(relief=400.0).values
    dem = utm_dem(tmp_path, z)
    out = tmp_path / "pair.tif"
    run = CliRunner().invoke(
        cli,
        [
            "insar",
            str(dem),
            "-o",
            str(out),
            "--baseline",
            "120",
            "--heading",
            "350",
            "--incidence",
            "38",
            "--days",
            "1",
            "--tau-days",
            "100",
            "--heights",
            str(tmp_path / "h.tif"),
            "--png",
            str(tmp_path / "p.png"),
            "-q",
        ],
    )
    assert run.exit_code == 0, run.output
    with rasterio.open(out) as f:
        names = list(f.descriptions)
        assert f.units[names.index("height_of_ambiguity")] == "m"
        coherence = f.read(names.index("coherence") + 1)
        ambiguity = f.read(names.index("height_of_ambiguity") + 1)
    with rasterio.open(tmp_path / "h.tif") as f:
        back = f.read(1)
    high = coherence > 0.85
    assert high.mean() > 0.2
    assert (np.abs(back - z[::-1])[high] < 0.1 * ambiguity[high]).all()
    code, text = cli_run(["insar", dem, "-o", tmp_path / "q.tif"], capsys)
    assert code == 2 and "--baseline" in text


def test_flat_earth_geotiff_bands_have_units(tmp_path, capsys):
    import rasterio

    dem = utm_dem(tmp_path, hills().values)
    code, text = cli_run(["sar", dem, "-o", tmp_path / "flat.tif", "-q"], capsys)
    assert code == 0, text
    with rasterio.open(tmp_path / "flat.tif") as f:
        units = dict(zip(f.descriptions, f.units))
    assert units == {
        "intensity": "1",
        "intensity_db": "dB",
        "local_incidence": "degrees",
        "mask": "1",
        "slant_range": "m",
        "illuminated_area": "1",
        "foreshortening": "1",
    }


def test_geoid_heights_are_never_taken_as_ellipsoidal_silently():
    """A compound CRS with EGM96 heights: converted with the geoid (the undulation near 45 N, 9 E is
    about +47 m, Lemoine et al. 1998) or refused when PROJ lacks the grid; never the heights unchanged."""
    from anisoterrain.grid import as_grid
    from anisoterrain.sar.earth import geodetic_nodes

    z = np.full((6, 6), 100.0)
    da = xr.DataArray(
        z, dims=("y", "x"), coords={"y": 4984000.0 + 30 * np.arange(6), "x": 500000.0 + 30 * np.arange(6)}
    )
    grid = dataclasses_replace(as_grid(da.assign_attrs(pixel_size=[30.0, 30.0])), crs="EPSG:32632+5773")
    try:
        nodes = geodetic_nodes(grid)
    except AnisoterrainError as error:
        assert "geoid grid" in str(error)
    else:
        assert "geoid" in nodes.height_reference
        assert 30.0 < float(np.mean(nodes.height - z)) < 60.0


def dataclasses_replace(obj, **changes):
    import dataclasses

    return dataclasses.replace(obj, **changes)
