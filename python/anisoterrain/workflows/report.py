"""Figures and the Markdown/HTML report of :func:`anisoterrain.reproduce.reproduce`."""

from __future__ import annotations

import base64
import html
import math
import re
from pathlib import Path

from ..io import write_together

__all__ = ["report_files", "write_figures", "write_report"]

#: The figures written per DEM: kind -> file name suffix.
FIGURES = {"heightmap": "heightmap", "polar_hurst": "polar_H", "polar_C": "polar_C"}


def report_files(paper_experiments) -> list[str]:
    """Names of every file :func:`write_figures`, :func:`write_views` and :func:`write_report` create."""
    names = [f"{exp.name}_{suffix}.png" for exp in paper_experiments for suffix in FIGURES.values()]
    return names + list(view_files(paper_experiments).values()) + ["report.md", "report.html"]


def view_files(paper_experiments) -> dict:
    """``{experiment name: file name}`` of the 3D views (:func:`write_views`)."""
    return {exp.name: f"{exp.name}_view.html" for exp in paper_experiments}


def write_views(out: Path, measured: dict, paper_experiments, *, force: bool = False) -> dict:
    """One 3D view (:func:`anisoterrain.view.write_view`) per paper experiment: its first seed's DEM
    with the polar plot of its H(theta). Returns ``{experiment name: file name}``."""
    from ..viz.view import view_html

    names = view_files(paper_experiments)
    writers = {}
    for exp in paper_experiments:
        m = measured[exp.name]
        page = view_html(m.first_dem, analysis=m.first_result, title=f"{exp.name}: {exp.label}")
        writers[Path(out) / names[exp.name]] = lambda tmp, page=page: tmp.write_text(page, encoding="utf-8")
    write_together(writers, force=force)
    return names


def _png_writer(fig):
    return lambda tmp: fig.savefig(tmp, format="png", dpi=72, bbox_inches="tight")


def write_figures(out: Path, measured: dict, paper_experiments, *, force: bool = False) -> dict:
    """Heightmaps (the paper's Fig 2, 4), polar plots of H (Fig 3, 5) and of C per DEM.

    All the PNGs land together; existing ones are refused unless ``force``. Returns
    ``{DEM name: {kind: file name}}``.
    """
    from ..viz import plot

    figures, writers = {}, {}
    for exp in paper_experiments:
        m = measured[exp.name]
        drawn = {
            "heightmap": plot.heightmap(m.first_dem, title=f"{exp.name}: {exp.label}"),
            "polar_hurst": plot.polar_hurst(
                m.azimuth,
                m.hurst,
                predicted=m.predicted,
                style=plot.PolarStyle(title=f"{exp.name}: H(azimuth), {len(m.V)} seeds"),
            ),
            "polar_C": plot.polar_c(m.azimuth, m.C, title=f"{exp.name}: C(azimuth)"),
        }
        files = {kind: f"{exp.name}_{FIGURES[kind]}.png" for kind in drawn}
        writers.update({Path(out) / files[kind]: _png_writer(fig) for kind, fig in drawn.items()})
        figures[exp.name] = files
    write_together(writers, force=force)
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


#: How many standard errors a difference may reach and still count as "within the spread" (about 95 %).
_SE_LIMIT = 2.0


def _paper_verdict(block, threshold):
    """The paper's verdict for a block with a paper V, or None."""
    return None if block.get("V_paper") is None else block["V_paper"] > threshold


def _verdict_clause(name, block, threshold) -> str:
    """ "DEM1 is judged isotropic, as the paper judges it" or the disagreement, from the mean V."""
    ours = _verdict(block["anisotropic"])
    paper = _paper_verdict(block, threshold)
    if paper is None:
        return f"{name} is judged {ours}"
    if paper == block["anisotropic"]:
        return f"{name} is judged {ours}, as in the paper"
    return f"{name} is judged {ours}, unlike the paper, which judges it {_verdict(paper)}"


def _against_threshold(block, threshold) -> str:
    """Where the mean V lies against T, in seed standard deviations, and whether the 5-95 % range crosses T."""
    gap = block["V_mean"] - threshold
    side = "above" if gap > 0 else "below"
    sd = block["V_sd"]
    size = f"{abs(gap):.3f} {side} T" + (f" ({abs(gap) / sd:.1f} seed standard deviations)" if sd > 0 else "")
    crosses = block["V_p05"] <= threshold <= block["V_p95"]
    return size + (", and its 5-95 % range straddles T" if crosses else f", its whole 5-95 % range {side} T")


def _standard_error(block) -> float:
    """Standard error of the mean V over the block's seeds (0 for a single seed)."""
    return block["V_sd"] / math.sqrt(block["seeds"]) if block["seeds"] > 1 else 0.0


def _gap(diff, se, reference) -> tuple[bool, str]:
    """(within the spread?, words) for a value ``diff`` away from ``reference``, with standard error ``se``."""
    side = "above" if diff > 0 else "below"
    if not (se > 0 and math.isfinite(se)):
        return False, f"{abs(diff):.3f} {side} {reference} (a single seed: no spread to judge it by)"
    k = abs(diff) / se
    if k <= _SE_LIMIT:
        return True, f"within {_SE_LIMIT:g} standard errors of {reference} ({k:.1f})"
    return False, f"{abs(diff):.3f} {side} {reference} ({k:.1f} standard errors)"


def _index(block, azimuth):
    az = list(block["azimuth_deg"])
    return az.index(azimuth) if azimuth in az else None


def _diagonal_artifact(names, blocks) -> str:
    """What C and H say at 45 and 135 degrees on the triangle-net runs (empty when they are not measured)."""
    ratios, slopes, within = [], [], []
    for name, b in zip(names, blocks):
        i45, i135 = _index(b, 45.0), _index(b, 135.0)
        if b.get("net") != "triangle" or i45 is None or i135 is None:
            return ""
        ratios.append(f"{b['C_mean'][i135] / b['C_mean'][i45]:.2f} ({name})")
        diff = b["H_mean"][i45] - b["H_mean"][i135]
        se = math.hypot(b["H_sd"][i45], b["H_sd"][i135]) / math.sqrt(b["seeds"]) if b["seeds"] > 1 else 0.0
        ok, words = _gap(diff, se, "H(135°)")
        mean_h = 0.5 * (b["H_mean"][i45] + b["H_mean"][i135])
        slopes.append(f"{name}'s H(45°) is {words}, {100 * abs(diff) / mean_h:.0f} % of H")
        within.append(ok)
    text = (
        " The triangle net's directional artifact (docs/theory.md#triangle-net-artifact) is a factor on the "
        "increments along one diagonal, so it moves the intercept and not the slope: C(135°)/C(45°) = "
        + " and ".join(ratios)
        + " (1 without the artifact), while "
        + "; ".join(slopes)
    )
    return text + (", so the slope-based V does not see it." if all(within) else ".")


def _fbs_paragraph(ex, threshold) -> str:
    names = [n for n in ("DEM1", "DEM2") if n in ex]
    fbs = [ex[n] for n in names]
    text = (
        f"**FBS ({', '.join(names)}).** An isotropic FBS has the same H in every direction, so the model predicts "
        + " and ".join(f"V = {b['V_predicted']:.3f}" for b in fbs)
        + "; any V measured on it is estimation noise and MPD artifact. We measure "
        + " and ".join(f"V = {b['V_mean']:.3f} ± {b['V_sd']:.3f}" for b in fbs)
        + f" over {fbs[0]['seeds']} seeds against the paper's "
        + " and ".join(_fmt(b["V_paper"]) for b in fbs)
        + ". "
        + "; ".join(f"{n}'s mean V is {_against_threshold(b, threshold)}" for n, b in zip(names, fbs))
        + f" (T = {threshold}): "
        + "; ".join(_verdict_clause(n, b, threshold) for n, b in zip(names, fbs))
        + "."
    )
    with_paper = [(n, b) for n, b in zip(names, fbs) if b.get("V_paper") is not None]
    if with_paper:
        text += (
            " A single-seed V such as the paper's is one draw from a distribution whose 5-95 % range the table "
            "gives; " + "; ".join(f"{n}'s {b['V_paper']:.3f} lies {_where(b)} that range" for n, b in with_paper) + "."
        )
        if any(_where(b) == "above" for _, b in with_paper):
            text += (
                " A V above the range points to a noisier estimator than ours (fewer pairs or longer lags, which "
                "the paper does not state) rather than to anisotropy."
            )
    return text + _diagonal_artifact(names, fbs)


def _exact_sentence(b, exact) -> str:
    """The exact generator against its prediction, and MPD's V against the exact generator's."""
    e_axes = _axis_hurst(exact)
    e_within, e_words = _gap(
        exact["V_mean"] - exact["V_predicted"], _standard_error(exact), f"the predicted {exact['V_predicted']:.3f}"
    )
    text = (
        f" The exact generator (rho = 0) gives H = {e_axes['0']:.3f} and {e_axes['90']:.3f} on the axes and "
        f"V = {exact['V_mean']:.3f} ± {exact['V_sd']:.3f}, {e_words}"
    )
    diff = b["V_mean"] - exact["V_mean"]
    m_within, m_words = _gap(diff, math.hypot(_standard_error(b), _standard_error(exact)), "the exact generator's")
    text += f"; MPD's V is {m_words}."
    if e_within and not m_within and diff < 0:
        text += (
            " That shortfall comes from 1D midpoint displacement itself, which is exact only between nodes adjacent "
            "at some level and, averaged over all positions, pulls a low H toward 1/2 "
            "(docs/theory.md#displacement-variance)."
        )
    return text


def _cfbs_paragraph(name, b, ex, threshold) -> str:
    rho0 = b.get("V_predicted_rho0")
    axes = _axis_hurst(b)
    text = f"**{name} ({b['label']}).** "
    if rho0 is not None:
        se = _standard_error(b)
        _, words13 = _gap(b["V_mean"] - b["V_predicted"], se, "eq 13's prediction")
        _, words0 = _gap(b["V_mean"] - rho0, se, "the rho = 0 one")
        text += (
            f"Eq 13 as the paper writes it (with its rho cross term) predicts V = {b['V_predicted']:.3f} at the "
            "estimator's lags; the generator realises rho only as a correlation of the two processes' draws (eq 13's "
            "cross term is not a valid variogram, docs/theory.md#rho-and-the-cross-term), for which the rho = 0 "
            f"prediction is V = {rho0:.3f}. We measure V = {b['V_mean']:.3f} ± {b['V_sd']:.3f} "
            f"(paper: {_fmt(b['V_paper'])}): {words13} and {words0}. "
        )
    else:
        text += (
            f"The model predicts V = {b['V_predicted']:.3f} at the estimator's lags; we measure "
            f"V = {b['V_mean']:.3f} ± {b['V_sd']:.3f} (paper: {_fmt(b['V_paper'])}). "
        )
    text += (
        f"Its mean V is {_against_threshold(b, threshold)}: {_verdict_clause(name, b, threshold)}"
        + _single_seed(b)
        + f" Along the axes the measured H is {axes['0']:.3f} at 0° and {axes['90']:.3f} at 90° against the "
        f"model's {axes['p0']:.3f} and {axes['p90']:.3f}."
    )
    exact = ex.get(f"{name}-exact")
    if exact is not None:
        text += _exact_sentence(b, exact)
    return text


def _why_paragraph(ex) -> str:
    """The reasons for the differences from the paper; (4) says what the exact generators' V shows."""
    text = (
        "**Why the numbers differ from the paper's.** (1) The lag window: H(theta) of a CFBS depends on the lag "
        "(corrected eq 15, docs/theory.md#local-hurst-exponent and #finite-scale-anisotropy), so V depends on "
        "which lags the fit uses, and the paper does not state them; our lags are listed in results.json. (2) The "
        "weight p is not stated; we use 0.5. (3) The estimator: every direction is fitted over the same lag "
        "lengths, with integer lag vectors whose true length and direction are used (at short lags an off-axis "
        "direction takes the nearest lattice direction; docs/analysis.md). "
        "(4) MPD is approximate (not stationary, creases at the coarse grid)"
    )
    exact = [(n, b) for n, b in ex.items() if b.get("method") in ("exact", "stein")]
    if exact:
        groups: dict[str, list[str]] = {"within": [], "above": [], "below": []}
        for n, b in exact:
            within, _ = _gap(b["V_mean"] - b["V_predicted"], _standard_error(b), "the prediction")
            key = "within" if within else ("above" if b["V_mean"] > b["V_predicted"] else "below")
            groups[key].append(n)
        parts = []
        if groups["within"]:
            parts.append(
                f"within {_SE_LIMIT:g} standard errors of the model's prediction for " + ", ".join(groups["within"])
            )
        for side in ("above", "below"):
            if groups[side]:
                parts.append(f"{side} it for " + ", ".join(groups[side]))
        text += "; the comparison table shows the other nets and the exact generators, whose V lies "
        text += "; ".join(parts)
        if any(abs(ex[n]["V_predicted"]) < 1e-9 for n in groups["above"]):
            text += (
                " (where the prediction is 0, a measured V, the range of noisy estimates over the directions, "
                "always exceeds it: docs/theory.md#anisotropy-index)"
            )
    return text + ". (5) Seeds: the paper shows one terrain per DEM; we show the spread over seeds."


def _rho_paragraph(ex) -> str:
    """rho's effect on V against the seed-to-seed spread of the difference (the same seeds: paired)."""
    effects: list[str] = []
    real: list[str] = []
    noise: list[str] = []
    for name in ("DEM3", "DEM4"):
        if name not in ex or f"{name}-rho0" not in ex:
            continue
        b, b0 = ex[name], ex[f"{name}-rho0"]
        diffs = [x - y for x, y in zip(b["V_seeds"], b0["V_seeds"])]
        n = len(diffs)
        diff = sum(diffs) / n
        se = math.sqrt(sum((d - diff) ** 2 for d in diffs) / (n - 1) / n) if n > 1 else 0.0
        if se > 0:
            within = abs(diff) <= _SE_LIMIT * se
            size = f"{abs(diff) / se:.1f} standard errors of the paired difference over {n} seeds"
        else:
            within, size = False, "a single seed: no spread to judge it by"
        effects.append(
            f"{name}: rho = {b['model'].get('rho', 0):g} gives V = {b['V_mean']:.3f}, rho = 0 gives "
            f"{b0['V_mean']:.3f}, a change of {diff:+.3f} ({size})"
        )
        (noise if within else real).append(name)
    if not effects:
        return ""
    text = "**The effect of rho.** " + "; ".join(effects) + "."
    if noise:
        text += (
            f" For {' and '.join(noise)} the change is within {_SE_LIMIT:g} standard errors: rho's effect on V is not "
            "distinguishable from the seed-to-seed noise."
        )
    if real:
        text += (
            f" For {' and '.join(real)} rho changes V beyond {_SE_LIMIT:g} standard errors: the correlated draws "
            "couple Bx and By where the two lattices' node indices are close (docs/theory.md#rho-and-the-cross-term), "
            "and at the estimator's longest lags that coupling reaches enough pixels to move V"
        )
        predicted = [
            f"{ex[n]['V_predicted'] - ex[n]['V_predicted_rho0']:+.3f} ({n})"
            for n in real
            if ex[n].get("V_predicted_rho0") is not None
        ]
        if predicted:
            text += "; eq 13's cross term, which no field realises, would change it by " + " and ".join(predicted)
        text += "."
    return text


def _discussion(results) -> list[str]:
    """The discussion's paragraphs; every claim in them is computed from ``results``."""
    ex = results["experiments"]
    threshold = results["settings"]["threshold"]
    lines = [_fbs_paragraph(ex, threshold)]
    lines += [_cfbs_paragraph(name, ex[name], ex, threshold) for name in ("DEM3", "DEM4") if name in ex]
    lines.append(_why_paragraph(ex))
    rho = _rho_paragraph(ex)
    if rho:
        lines.append(rho)
    return lines


def write_report(out: Path, results: dict, figures: dict, *, views: dict | None = None, force: bool = False) -> None:
    """``report.md`` and a self-contained ``report.html`` (the figures in ``out`` embedded).

    ``views`` (``{experiment name: file name}``, from :func:`write_views`) adds a link to each
    experiment's 3D view. Both files land together; existing ones are refused unless ``force``.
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
        md += [f"### {name}", ""]
        if views and name in views:
            # named, not linked: the repository's copy of the report (docs/paper-reproduction) does not
            # commit the views (megabytes each), and a link to a file that is not there is a broken link
            md += [
                f"{name} in 3D: `{views[name]}` beside this report (a self-contained page: open it in a browser)",
                "",
            ]
        md += [
            f"![{name} heightmap]({files['heightmap']})",
            f"![{name} H(azimuth)]({files['polar_hurst']})",
            f"![{name} C(azimuth)]({files['polar_C']})",
            "",
        ]
    text = "\n".join(md) + "\n"
    page = _to_html(text, Path(out))
    write_together(
        {
            Path(out) / "report.md": lambda tmp: tmp.write_text(text),
            Path(out) / "report.html": lambda tmp: tmp.write_text(page),
        },
        force=force,
    )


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
