"""What a SAR sees of a DEM: simulated images, raw echoes, focusing and impulse responses.

* :func:`simulate` -- the image of a DEM (layover, shadow, foreshortening; beta0, sigma0,
  gamma0; speckle), on the DEM's grid or in (azimuth, slant range) cells;
* :func:`radar_geometry` -- the radar geometry of every node (slant range, local incidence, masks);
* :func:`point_echo`, :func:`scene_echo` -- stripmap raw data of point targets or of a DEM;
* :func:`range_doppler` -- focusing by the range-Doppler algorithm;
* :func:`impulse_response` -- resolution, PSLR and ISLR of a focused point target;
* :func:`orbit_image`, :func:`orbit_geometry`, :func:`geocode` -- a DEM seen from a real orbit
  (:class:`Orbit`: state vectors, :func:`read_orbit`, :func:`circular_orbit`) on the WGS84
  ellipsoid: zero-Doppler geometry, masks, beta0/sigma0/gamma0 and terrain-flattened gamma0;
* :func:`interferogram`, :func:`invert_heights` -- a repeat-pass pair and its phase -> height.

Their options are objects: :class:`Sensor` (the platform and its look), :class:`ImageSpec` (the
image made: radiometry, speckle, geometry, cells), :class:`Surface` (the backscatter and land
cover), :class:`EchoSpec` (a scene echo) and :class:`Radar` (the system of the echoes); each
function also takes their fields as keywords.

``docs/sar.md`` gives the formulas, conventions and references.
"""

from .backscatter import Surface, cosine_law, muhleman
from .echo import EchoSpec, Radar, point_echo, scene_echo
from .focus import range_doppler
from .geometry import LAYOVER, MASK_CODES, SHADOW, Sensor, radar_geometry
from .image import ImageSpec, simulate, to_db
from .insar import Interferometry, baseline_orbit, interferogram, invert_heights
from .irf import impulse_response
from .orbit import Orbit, circular_orbit, read_orbit, write_orbit
from .orbital import RadarGrid, geocode, orbit_geometry, orbit_image, scene_orbit
from .speckle import apply_speckle, speckle_factors

__all__ = [
    "LAYOVER",
    "MASK_CODES",
    "SHADOW",
    "EchoSpec",
    "ImageSpec",
    "Interferometry",
    "Orbit",
    "Radar",
    "RadarGrid",
    "Sensor",
    "Surface",
    "apply_speckle",
    "baseline_orbit",
    "circular_orbit",
    "cosine_law",
    "geocode",
    "impulse_response",
    "interferogram",
    "invert_heights",
    "muhleman",
    "orbit_geometry",
    "orbit_image",
    "point_echo",
    "radar_geometry",
    "range_doppler",
    "read_orbit",
    "scene_echo",
    "scene_orbit",
    "simulate",
    "speckle_factors",
    "to_db",
    "write_orbit",
]
