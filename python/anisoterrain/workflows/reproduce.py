"""The paper's experiments (Xia et al. 2009, section 5), over many seeds, with what it could not show.

DEM1 and DEM2 are FBS by the triangle-net MPD with H = 0.35 and 0.7; DEM3 and DEM4 are CFBS
with rho = 0.8, sigma_x = sigma_y = 1 and (Hx, Hy) = (0.3, 0.6) and (0.4, 0.8); 1024 x 1024
points at 2 m; H measured in 24 directions. The paper does not state p (we use 0.5), its
lags, or its seeds; :func:`reproduce` therefore reports distributions over seeds and the
model's prediction at the estimator's own lags.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np

from .._shared.errors import AnisoterrainError
from ..generation.terrain import GenerationSpec, generate, uses_net
from ..models.base import CFBS, FBS

__all__ = ["PAPER_EXPERIMENTS", "THRESHOLD", "Experiment", "comparison_experiments", "measure", "reproduce"]

#: The paper's anisotropy threshold T (eq 18).
THRESHOLD = 0.5

#: The file of every number :func:`reproduce` measures.
RESULTS = "results.json"


@dataclass(frozen=True)
class Experiment:
    """One terrain recipe measured over seeds."""

    name: str
    model: FBS | CFBS
    method: str = "mpd"
    net: str = "triangle"
    v_paper: float | None = None
    note: str = ""

    @property
    def label(self) -> str:
        if isinstance(self.model, CFBS):
            m = self.model
            return f"CFBS Hx={m.hx:g} Hy={m.hy:g} rho={m.rho:g} p={m.p:g} ({self.method})"
        what = f"{self.net} MPD" if self.method == "mpd" else self.method
        return f"FBS H={self.model.hurst:g} ({what})"


PAPER_EXPERIMENTS = (
    Experiment("DEM1", FBS(0.35), v_paper=0.254),
    Experiment("DEM2", FBS(0.7), v_paper=0.239),
    Experiment("DEM3", CFBS(0.3, 0.6, rho=0.8, p=0.5), v_paper=0.774),
    Experiment("DEM4", CFBS(0.4, 0.8, rho=0.8, p=0.5), v_paper=0.681),
)


def comparison_experiments():
    """What the paper could not show: every MPD net and the exact generators next to the
    paper's triangle net, and the effect of rho (0 against 0.8)."""
    out = []
    for base in PAPER_EXPERIMENTS[:2]:
        for net in ("quad", "diamond-square"):
            out.append(Experiment(f"{base.name}-{net}", base.model, net=net, note=f"{base.name} with the {net} net"))
        out.append(
            Experiment(f"{base.name}-stein", base.model, method="stein", note=f"{base.name} by Stein's exact method")
        )
    for base in PAPER_EXPERIMENTS[2:]:
        m = base.model
        rho0 = CFBS(m.hx, m.hy, m.sigma_x, m.sigma_y, m.p, 0.0)
        out.append(Experiment(f"{base.name}-rho0", rho0, note=f"{base.name} with rho = 0 (MPD)"))
        out.append(
            Experiment(f"{base.name}-exact", rho0, method="exact", note=f"{base.name} with rho = 0 by exact fBm")
        )
    return tuple(out)


@dataclass
class Measured:
    """The measurements of one experiment over its seeds."""

    experiment: Experiment
    azimuth: np.ndarray
    hurst: np.ndarray  # (seeds, directions)
    C: np.ndarray  # (seeds, directions)
    V: np.ndarray  # (seeds,)
    predicted: np.ndarray  # (directions,)
    predicted_rho0: np.ndarray | None
    lags_m: list = field(default_factory=list)
    lag_vectors: list = field(default_factory=list)
    first_dem: object = None
    first_result: object = None

    def summary(self) -> dict:
        from ..analysis.directional import anisotropy_index

        exp = self.experiment
        v_pred = float(anisotropy_index(self.predicted))
        block = {
            "label": exp.label,
            "note": exp.note,
            "model": exp.model.params(),
            "method": exp.method,
            "net": exp.net if uses_net(exp.model, exp.method) else None,
            "seeds": int(len(self.V)),
            "V_seeds": self.V.tolist(),
            "V_mean": float(self.V.mean()),
            "V_sd": float(self.V.std(ddof=1)) if len(self.V) > 1 else 0.0,
            "V_p05": float(np.percentile(self.V, 5)),
            "V_p95": float(np.percentile(self.V, 95)),
            "V_predicted": v_pred,
            "V_paper": exp.v_paper,
            "threshold": THRESHOLD,
            "anisotropic": bool(self.V.mean() > THRESHOLD),
            "anisotropic_fraction": float(np.mean(self.V > THRESHOLD)),
            "anisotropic_predicted": bool(v_pred > THRESHOLD),
            "azimuth_deg": self.azimuth.tolist(),
            "H_mean": self.hurst.mean(axis=0).tolist(),
            "H_sd": (self.hurst.std(axis=0, ddof=1) if len(self.V) > 1 else 0 * self.hurst[0]).tolist(),
            "H_predicted": self.predicted.tolist(),
            "C_mean": self.C.mean(axis=0).tolist(),
            "lags_m": [list(map(float, lags)) for lags in self.lags_m],
            "lag_vectors_px": [np.asarray(v).tolist() for v in self.lag_vectors],
        }
        if self.predicted_rho0 is not None:
            block["V_predicted_rho0"] = float(anisotropy_index(self.predicted_rho0))
            block["H_predicted_rho0"] = self.predicted_rho0.tolist()
        return block


def measure(experiment, seeds, *, size=1024, pixel_size=2.0, directions=24, on_seed=None) -> Measured:
    """Generate ``experiment`` for every seed and measure H in ``directions`` azimuths."""
    from ..analysis.directional import anisotropy_index, directional_hurst

    hurst, cs, vs = [], [], []
    first_dem = first = None
    for seed in seeds:
        spec = GenerationSpec(method=experiment.method, net=experiment.net, pixel_size=pixel_size)
        dem = generate(experiment.model, size, seed=seed, spec=spec)
        # The paper's estimator: the mean absolute increment of its eq 6 (the madogram, moment 1).
        result = directional_hurst(dem, directions=directions, moment=1)
        hurst.append(result.hurst)
        cs.append(result.C)
        vs.append(anisotropy_index(result.hurst))
        if first is None:
            first_dem, first = dem, result
        if on_seed is not None:
            on_seed()
    assert first is not None and first_dem is not None, "seeds is empty"
    # The model's slope over the estimator's own lag vectors (world frame, meters, like L).
    length = float(first_dem.attrs["reference_length_m"])
    vectors = first.world_lag_vectors()
    predicted = experiment.model.predicted_hurst(first.azimuth, vectors, reference_length=length)
    predicted_rho0 = None
    if isinstance(experiment.model, CFBS) and experiment.model.rho != 0:
        m = experiment.model
        rho0 = CFBS(m.hx, m.hy, m.sigma_x, m.sigma_y, m.p, 0.0, m.azimuth)
        predicted_rho0 = rho0.predicted_hurst(first.azimuth, vectors, reference_length=length)
    return Measured(
        experiment=experiment,
        azimuth=np.asarray(first.azimuth, dtype=float),
        hurst=np.asarray(hurst),
        C=np.asarray(cs),
        V=np.asarray(vs, dtype=float),
        predicted=np.asarray(predicted),
        predicted_rho0=predicted_rho0,
        lags_m=list(first.lags),
        lag_vectors=list(first.lag_vectors),
        first_dem=first_dem,
        first_result=first,
    )


def reproduce(out_dir, *, seeds=20, size=1024, pixel_size=2.0, compare=True, progress=True, force=False):
    """Run the paper's experiments and write DEMs, figures, results.json and the report.

    Every output lands together when the whole run succeeds (:func:`anisoterrain.io.atomic_folder`):
    an error or an interrupt at any point leaves none of them and no temporary file.

    Parameters
    ----------
    out_dir : path
        Output folder (created; its parent must exist). Existing outputs are refused before any
        work unless ``force``; other files in it are left alone.
    seeds : int
        Seeds 0 .. seeds - 1 for every experiment.
    size : int
        Points per side (the paper's 1024).
    pixel_size : float
        Point spacing in meters.
    compare : bool
        Also measure the other nets, the exact generators and rho = 0.
    progress : bool
        A progress bar on stderr.
    force : bool
        Replace existing outputs.

    Returns
    -------
    dict
        The contents of ``results.json``.
    """
    from ..io import atomic_folder
    from .report import report_files

    _check_settings(seeds, size, pixel_size)
    names = [f"{exp.name}.tif" for exp in PAPER_EXPERIMENTS] + [RESULTS] + report_files(PAPER_EXPERIMENTS)
    experiments = PAPER_EXPERIMENTS + (comparison_experiments() if compare else ())
    with atomic_folder(out_dir, names=names, force=force) as stage:
        measured = _measure_all(experiments, seeds, size, pixel_size, progress)
        results = _results(measured, seeds, size, pixel_size)
        _write_outputs(stage, measured, results)
    return results


def _check_settings(seeds, size, pixel_size):
    if not (isinstance(seeds, int) and seeds >= 1):
        raise AnisoterrainError(f"seeds must be an integer >= 1, got {seeds!r}")
    if not (isinstance(size, int) and size >= 65):
        raise AnisoterrainError(f"size must be an integer >= 65 (the estimator needs room for its lags), got {size!r}")
    if not (isinstance(pixel_size, (int, float)) and math.isfinite(pixel_size) and pixel_size > 0):
        raise AnisoterrainError(f"pixel_size must be a number > 0, got {pixel_size!r}")


def _measure_all(experiments, seeds, size, pixel_size, progress):
    """{name: Measured} of every experiment over seeds 0 .. seeds - 1."""
    from .._shared.progress import progress_bar

    measured = {}
    total = len(experiments) * seeds
    with progress_bar(total, desc="reproduce", unit="DEM", show=progress) as bar:
        for exp in experiments:
            measured[exp.name] = measure(
                exp, range(seeds), size=size, pixel_size=pixel_size, on_seed=lambda: bar.update(1)
            )
    return measured


def _results(measured, seeds, size, pixel_size):
    """The contents of results.json."""
    from .._shared.version import __version__

    return {
        "settings": {
            "seeds": seeds,
            "size": size,
            "pixel_size_m": pixel_size,
            "directions": 24,
            "threshold": THRESHOLD,
            "p": 0.5,
            "p_note": "the paper does not state p; 0.5 is used",
            "anisoterrain_version": __version__,
        },
        "experiments": {name: m.summary() for name, m in measured.items()},
    }


def _write_outputs(folder, measured, results):
    """The first seed's DEMs, results.json, the figures and the report, into ``folder``."""
    from ..io import write_dem
    from .report import write_figures, write_report, write_views

    for exp in PAPER_EXPERIMENTS:
        write_dem(folder / f"{exp.name}.tif", measured[exp.name].first_dem)
    (folder / RESULTS).write_text(json.dumps(results, indent=1))
    figures = write_figures(folder, measured, PAPER_EXPERIMENTS)
    views = write_views(folder, measured, PAPER_EXPERIMENTS)
    write_report(folder, results, figures, views=views)
