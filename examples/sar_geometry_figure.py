"""The figure of docs/sar.md's orbit geometry: the orbit, the zero-Doppler plane, the slant range,
and layover and shadow along a range line.

Run: python examples/sar_geometry_figure.py [OUT_DIR]

Writes OUT_DIR/sar_orbit_geometry.png (default: docs/images/). Left: a circular orbit
(anisoterrain.sar.circular_orbit, 693 km, 38 deg incidence, looking east) in east-north-up km
around the scene centre: the track, the sensor at the scene centre's zero-Doppler time, its
velocity, the zero-Doppler plane through it (perpendicular to the velocity) and the slant range
to the centre. Right: a ridge profile along the range line, each node coloured by the mask that
``orbit_geometry`` computes for it, with the rays at the local incidence that bound the layover
(the foot and the crest at equal slant range) and the shadow (the ray grazing the crest).
"""

import math
import sys
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.figure import Figure

from anisoterrain.sar import circular_orbit, orbit_geometry
from anisoterrain.sar.orbit import enu_basis, geodetic_to_ecef

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parent.parent / "docs" / "images"
out.mkdir(parents=True, exist_ok=True)
place = (10.0, 45.0)
orbit = circular_orbit((*place, 0.0), altitude=693e3, incidence=38.0, look_azimuth=0.0, half_span=100.0)
centre = geodetic_to_ecef(*place, 0.0)
east, north, up = enu_basis(*place)
frame = np.stack([east, north, up])
track = (orbit.positions - centre) @ frame.T / 1e3
t0 = orbit.zero_doppler(centre)
p, v, _ = (s[0] for s in orbit.states([t0]))
sensor = frame @ (p - centre) / 1e3
velocity = frame @ v / np.linalg.norm(v)

fig = Figure(figsize=(13, 5.4))
ax = fig.add_subplot(1, 2, 1, projection="3d")
ax.plot(*track.T, color="tab:blue", label="orbit (ECEF, 10 s state vectors)")
ax.scatter(*sensor, color="tab:blue", s=30)
ax.quiver(*sensor, *(150 * velocity), color="tab:blue", arrow_length_ratio=0.2, label="velocity")
ax.plot(*np.stack([sensor, [0, 0, 0]]).T, color="tab:red", label="slant range R at zero Doppler")
# the zero-Doppler plane: through the sensor, perpendicular to the velocity
w1 = -sensor / np.linalg.norm(sensor)
w2 = np.cross(velocity, w1)
corners = [sensor + a * 900 * w1 + b * 500 * w2 for a, b in ((-0.1, -1), (-0.1, 1), (1.1, 1), (1.1, -1))]
xs, ys, zs = (np.array([c[i] for c in corners + corners[:1]]) for i in range(3))
ax.plot(xs, ys, zs, color="tab:green", lw=0.8)
ax.plot_trisurf(xs[:4], ys[:4], zs[:4], color="tab:green", alpha=0.15)
ax.text(*(corners[2] * 0.98), "zero-Doppler plane", color="tab:green", fontsize=8)
ground = np.linspace(-300, 300, 2)
gx, gy = np.meshgrid(ground, ground)
ax.plot_surface(gx, gy, np.zeros_like(gx), color="0.7", alpha=0.3)
ax.scatter(0, 0, 0, color="k", s=20)
ax.text(0, 0, -60, "scene centre", fontsize=8)
ax.set_xlabel("east (km)")
ax.set_ylabel("north (km)")
ax.set_zlabel("up (km)")
ax.set_title("orbit, zero-Doppler plane and slant range", fontsize=10)
ax.legend(loc="upper left", fontsize=7)

# a ridge across the range line: the sensor is to the south, looking north
dy, height = 5.0, 500.0
y = np.arange(600) * dy
crest = 1500.0
z = np.maximum(
    0,
    np.where(
        y < crest, height - (crest - y) * math.tan(math.radians(50)), height - (y - crest) * math.tan(math.radians(65))
    ),
)
dem = xr.DataArray(np.repeat(z[:, None], 8, axis=1), dims=("y", "x"), coords={"y": y, "x": np.arange(8) * dy})
look = circular_orbit((*place, 150.0), altitude=700e3, incidence=35.0, look_azimuth=90.0)
geo = orbit_geometry(dem, look, place=place)
mask = geo["mask"].values[:, 4]
theta = math.radians(float(np.median(geo.incidence.values)))
bx = fig.add_subplot(1, 2, 2)
bx.plot(y, z, color="k", lw=0.8)
colours = {0: "0.6", 1: "tab:red", 2: "tab:blue", 3: "tab:purple"}
names = {0: "0 none", 1: "1 layover", 2: "2 shadow", 3: "3 layover and shadow"}
for code, colour in colours.items():
    hit = mask == code
    bx.scatter(y[hit], z[hit], s=6, color=colour, label=names[code])
foot = crest - height / math.tan(math.radians(50))
span = 900.0
down = np.array([math.sin(theta), -math.cos(theta)])  # from the sensor toward the ground, along +y
for start, text in ((np.array([crest, height]), "ray grazing the crest: shadow behind it"),):
    end = start + span * down / abs(down[1]) * (height / span)
    bx.plot(
        [start[0] - 0.9 * span * down[0], end[0]],
        [start[1] - 0.9 * span * down[1], end[1]],
        "--",
        color="tab:blue",
        lw=0.8,
    )
    bx.text(end[0] + 10, end[1] + 15, text, color="tab:blue", fontsize=8)
# equal slant range: the wavefront through the crest is perpendicular to the line of sight
front = np.array([math.cos(theta), math.sin(theta)])
p0 = np.array([crest, height])
wave = np.array([p0 - height / math.sin(theta) * front, p0 + 0.05 * height * front])
bx.plot(wave[:, 0], wave[:, 1], ":", color="tab:red", lw=1.0)
bx.text(wave[0, 0] - 60, wave[0, 1] + 40, "equal slant range as the crest", color="tab:red", fontsize=8)
bottom = np.array([crest - 450.0, 560.0])
top = bottom + 220.0 * np.array([-math.sin(theta), math.cos(theta)])
bx.annotate("", xy=tuple(top), xytext=tuple(bottom), arrowprops=dict(arrowstyle="->", color="k"))
bx.text(bottom[0] + 15, bottom[1], "to the sensor", fontsize=8)
bx.set_xlim(foot - 600, crest + 700)
bx.set_ylim(-50, height + 350)
bx.set_aspect("equal")
bx.set_xlabel("ground range along the range line (m), far range to the right")
bx.set_ylabel("height (m)")
bx.set_title(f"layover and shadow of a 50/65 deg ridge at {math.degrees(theta):.1f} deg incidence", fontsize=10)
bx.legend(loc="upper right", fontsize=8)
fig.tight_layout()
fig.savefig(out / "sar_orbit_geometry.png", dpi=90)
print(out / "sar_orbit_geometry.png")
