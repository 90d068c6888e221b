"""What a SAR sees of a DEM: simulated images, raw echoes, focusing and impulse responses.

* :func:`simulate` -- the image of a DEM (layover, shadow, foreshortening; beta0, sigma0,
  gamma0; speckle), on the DEM's grid or in (azimuth, slant range) cells;
* :func:`radar_geometry` -- the radar geometry of every node (slant range, local incidence, masks);
* :func:`point_echo`, :func:`scene_echo` -- stripmap raw data of point targets or of a DEM;
* :func:`range_doppler` -- focusing by the range-Doppler algorithm;
* :func:`impulse_response` -- resolution, PSLR and ISLR of a focused point target.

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
from .irf import impulse_response
from .speckle import apply_speckle, speckle_factors

__all__ = [
    "LAYOVER",
    "MASK_CODES",
    "SHADOW",
    "EchoSpec",
    "ImageSpec",
    "Radar",
    "Sensor",
    "Surface",
    "apply_speckle",
    "cosine_law",
    "impulse_response",
    "muhleman",
    "point_echo",
    "radar_geometry",
    "range_doppler",
    "scene_echo",
    "simulate",
    "speckle_factors",
    "to_db",
]
