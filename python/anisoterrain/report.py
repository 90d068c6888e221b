"""Figures and the Markdown/HTML report of :func:`anisoterrain.reproduce.reproduce`."""

from __future__ import annotations

import base64
import html
import re
from pathlib import Path


__all__ = ["write_figures", "write_report", "report_files"]

#: The figures written per DEM: kind -> file name suffix.
FIGURES = {"heightmap": "heightmap", "polar_hurst": "polar_H", "polar_C": "polar_C"}


def report_files(paper_experiments) -> list[str]:
    """Names of every file :func:`write_figures` and :func:`write_report` create."""
    names = [f"{exp.name}_{suffix}.png" for exp in paper_experiments for suffix in FIGURES.values()]
    return names + ["report.md", "report.html"]


def _write_together(writers, force):
    """``{path: write(temporary_path)}``: every file lands, or none (:func:`anisoterrain.io.atomic_outputs`)."""
    from .io import atomic_outputs

    with atomic_outputs(list(writers), force=force) as temps:
        for write, tmp in zip(writers.values(), temps, strict=True):
            write(tmp)


def _png_writer(fig):
    return lambda tmp: fig.savefig(tmp, format="png", dpi=72, bbox_inches="tight")


def write_figures(out: Path, measured: dict, paper_experiments, *, force: bool = False) -> dict:
    """Heightmaps (the paper's Fig 2, 4), polar plots of H (Fig 3, 5) and of C per DEM.

    All the PNGs land together; existing ones are refused unless ``force``. Returns
    ``{DEM name: {kind: file name}}``.
    """
    from . import plot

    figures, writers = {}, {}
    for exp in paper_experiments:
        m = measured[exp.name]
        drawn = {
            "heightmap": plot.heightmap(m.first_dem, title=f"{exp.name}: {exp.label}"),
            "polar_hurst": plot.polar_hurst(
                m.azimuth, m.hurst, predicted=m.predicted, title=f"{exp.name}: H(azimuth), {len(m.V)} seeds"
            ),
            "polar_C": plot.polar_c(m.azimuth, m.C, title=f"{exp.name}: C(azimuth)"),
        }
        files = {kind: f"{exp.name}_{FIGURES[kind]}.png" for kind in drawn}
        writers.update({Path(out) / files[kind]: _png_writer(fig) for kind, fig in drawn.items()})
        figures[exp.name] = files
    _write_together(writers, force)
    return figures


def _fmt(value, digits=3):
    return "n/a" if value is None else f"{value:.{digits}f}"


def _verdict(flag):
    return "anisotropic" if flag else "isotropic"


def _row(name, block):
    v = f"{block['V_mean']:.3f} ± {block['V_sd']:.3f} [{block['V_p05']:.3f}, {block['V_p95']:.3f}]"
    rho0 = block.get("V_predicted_rho0")
    predicted = _fmt(block["V_predicted"]) + (f" (rho = 0: {rho0:.3f})" if rho0 is not None else "")
    paper = _fmt(block["V_paper"])
    share = f"{100 * block['anisotropic_fraction']:.0f} %"
    return f"| {name} | {block['label']} | {paper} | {v} | {predicted} | {_verdict(block['anisotropic'])} | {share} |"


def _single_seed(block) -> str:
    """How often one terrain alone gets the mean's verdict."""
    share = block["anisotropic_fraction"] if block["anisotropic"] else 1 - block["anisotropic_fraction"]
    if share == 1:
        return f", and every one of the {block['seeds']} terrains alone gets the same verdict."
    return (
        f"; one terrain alone gets that verdict in {100 * share:.0f} % of the seeds, so a single seed, as in the "
        "paper, can give either verdict."
    )


def _where(block) -> str:
    """Where the paper's V lies relative to the measured 5-95 % range."""
    if block["V_paper"] > block["V_p95"]:
        return "above"
    if block["V_paper"] < block["V_p05"]:
        return "below"
    return "inside"


def _axis_hurst(block) -> dict:
    """Measured mean and predicted H at azimuths 0 and 90 degrees of a results block."""
    az = list(block["azimuth_deg"])
    i0, i90 = az.index(0.0), az.index(90.0)
    return {
        "0": block["H_mean"][i0],
        "90": block["H_mean"][i90],
        "p0": block["H_predicted"][i0],
        "p90": block["H_predicted"][i90],
    }


def _discussion(results) -> list[str]:
    ex = results["experiments"]
    lines = []
    fbs = [ex[n] for n in ("DEM1", "DEM2")]
    lines.append(
        "**FBS (DEM1, DEM2).** An isotropic FBS has the same H in every direction, so the model predicts "
        f"V = {fbs[0]['V_predicted']:.3f} and {fbs[1]['V_predicted']:.3f}; any V measured on it is estimation "
        f"noise and MPD artifact. We measure V = {fbs[0]['V_mean']:.3f} ± {fbs[0]['V_sd']:.3f} and "
        f"{fbs[1]['V_mean']:.3f} ± {fbs[1]['V_sd']:.3f} over {fbs[0]['seeds']} seeds against the paper's "
        f"{fbs[0]['V_paper']:.3f} and {fbs[1]['V_paper']:.3f}: both are far below T = {results['settings']['threshold']}, "
        "so the verdict (isotropic) agrees. A single-seed V such as the paper's is one draw from a distribution whose "
        "5-95 % range the table gives; "
        + "; ".join(f"{n}'s {b['V_paper']:.3f} lies {_where(b)} that range" for n, b in zip(("DEM1", "DEM2"), fbs))
        + ". A V above the range points to a noisier estimator than ours (fewer pairs or longer lags, which the "
        "paper does not state) rather than to anisotropy. The triangle net's directional artifact (NOTES.md 2.6) shows "
        "in the intercept C(theta) "
        "(the polar C figures: larger along one diagonal), not in the slope-based V."
    )
    for name in ("DEM3", "DEM4"):
        b = ex[name]
        rho0 = b.get("V_predicted_rho0")
        axes = _axis_hurst(b)
        text = (
            f"**{name} ({b['label']}).** Eq 13 as the paper writes it (with its rho cross term) predicts "
            f"V = {b['V_predicted']:.3f} at the estimator's lags; the generator realises rho only as a correlation of the "
            f"two processes' draws (eq 13's cross term is not a valid variogram, NOTES.md 2.2), so its terrain follows the "
            f"rho = 0 prediction, V = {_fmt(rho0)}. We measure V = {b['V_mean']:.3f} ± {b['V_sd']:.3f} "
            f"(paper: {b['V_paper']:.3f}); the verdict is {_verdict(b['anisotropic'])}, as in the paper"
            + _single_seed(b)
            + " "
            f"Along the axes the measured H is {axes['0']:.3f} at 0° and {axes['90']:.3f} at 90° against the model's "
            f"{axes['p0']:.3f} and {axes['p90']:.3f}."
        )
        exact = ex.get(f"{name}-exact")
        if exact is not None:
            e_axes = _axis_hurst(exact)
            text += (
                f" The exact generator (rho = 0) gives {e_axes['0']:.3f} and {e_axes['90']:.3f} and V = "
                f"{exact['V_mean']:.3f} ± {exact['V_sd']:.3f} against the predicted {exact['V_predicted']:.3f}: the "
                "shortfall of MPD's V comes from 1D midpoint displacement itself, which is exact only at dyadic lags "
                "between the nodes of a level and, averaged over all positions, pulls a low H toward 1/2."
            )
        lines.append(text)
    lines.append(
        "**Why the numbers differ from the paper's.** (1) The lag window: H(theta) of a CFBS depends on the lag "
        "(corrected eq 15, NOTES.md 2.3-2.4), so V depends on which lags the fit uses, and the paper does not state "
        "them; our lags are listed in results.json. (2) The weight p is not stated; we use 0.5. (3) The estimator: "
        "lattice directions other than the axes and diagonals use multiples of a primitive vector close to the azimuth, "
        "with its true length and direction. (4) MPD is approximate (not stationary, creases at the coarse grid); the "
        "comparison table shows the other nets and the exact generators, whose V matches the model's prediction "
        "without MPD's bias. (5) Seeds: the paper shows one terrain per DEM; we show the spread over seeds."
    )
    effect = []
    for name in ("DEM3", "DEM4"):
        if f"{name}-rho0" in ex:
            effect.append(
                f"{name}: rho = 0.8 gives V = {ex[name]['V_mean']:.3f}, rho = 0 gives {ex[name + '-rho0']['V_mean']:.3f}"
            )
    if effect:
        lines.append(
            "**The effect of rho.** " + "; ".join(effect) + ". The correlated draws couple Bx(x) and By(y) only where "
            "the two lattices' node indices coincide, so rho barely changes the directional exponents."
        )
    return lines


def write_report(out: Path, results: dict, figures: dict, *, force: bool = False) -> None:
    """``report.md`` and a self-contained ``report.html`` (the figures in ``out`` embedded).

    Both land together; existing ones are refused unless ``force``.
    """
    ex = results["experiments"]
    s = results["settings"]
    md = [
        "# Reproduction of Xia, Zhou & Yao (2009), section 5",
        "",
        f"{s['size']} x {s['size']} points at {s['pixel_size_m']} m, H measured in {s['directions']} directions, "
        f"{s['seeds']} seeds per DEM (seeds 0..{s['seeds'] - 1}), p = {s['p']} ({s['p_note']}), threshold T = {s['threshold']}. "
        f"Made by `anisoterrain reproduce` (anisoterrain {s['anisoterrain_version']}); every number below is in results.json.",
        "",
        "## The paper's experiments",
        "",
        "| DEM | terrain | V paper | V measured: mean ± sd [5 %, 95 %] | V predicted | verdict (mean V) | seeds with V > T |",
        "|---|---|---|---|---|---|---|",
    ]
    md += [_row(name, ex[name]) for name in ("DEM1", "DEM2", "DEM3", "DEM4")]
    others = [n for n in ex if n not in ("DEM1", "DEM2", "DEM3", "DEM4")]
    if others:
        md += [
            "",
            "## What the paper could not show: other nets, exact generators, rho",
            "",
            "| run | terrain | V paper | V measured: mean ± sd [5 %, 95 %] | V predicted | verdict (mean V) | seeds with V > T |",
            "|---|---|---|---|---|---|---|",
        ]
        md += [_row(name, ex[name]) for name in others]
    md += ["", "## Discussion", ""]
    for paragraph in _discussion(results):
        md += [paragraph, ""]
    md += ["## Figures", ""]
    for name, files in figures.items():
        md += [f"### {name}", "", f"![{name} heightmap]({files['heightmap']})", f"![{name} H(azimuth)]({files['polar_hurst']})", f"![{name} C(azimuth)]({files['polar_C']})", ""]
    text = "\n".join(md) + "\n"
    page = _to_html(text, Path(out))
    _write_together({Path(out) / "report.md": lambda tmp: tmp.write_text(text),
                     Path(out) / "report.html": lambda tmp: tmp.write_text(page)}, force)


def _to_html(markdown_text: str, folder: Path) -> str:
    """A self-contained page: Markdown rendered by the `markdown` package, PNGs inlined."""
    import markdown

    body = markdown.markdown(markdown_text, extensions=["tables"])

    def inline(match):
        path = folder / html.unescape(match.group(2))
        data = base64.b64encode(path.read_bytes()).decode("ascii")
        return f'{match.group(1)}"data:image/png;base64,{data}"'

    body = re.sub(r'(<img[^>]*src=)"([^"]+\.png)"', inline, body)
    style = "body{font-family:sans-serif;max-width:70em;margin:auto;padding:1em}table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:.3em .6em}img{max-width:32%}"
    return f"<!doctype html><html><head><meta charset='utf-8'><title>anisoterrain: paper reproduction</title><style>{style}</style></head><body>{body}</body></html>\n"


