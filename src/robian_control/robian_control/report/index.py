"""index.html: the headline numbers, the figures with their captions, the skipped list."""

from __future__ import annotations

import html

from robian_control.support import ZMP_MARGIN_M


def _headline(summary: dict) -> list[tuple[str, str]]:
    rows: list[tuple[str, str]] = []
    w = summary.get("walk")
    run = summary.get("run") or {}
    if run:  # the run's state first: an aborted run gets no walk verdict
        rows.append(("run", run["line"]))
        if run.get("aborted"):
            rows.append(("verdict", run["no_verdict"]))
    if summary.get("realtime_verdict"):
        rows.append(("real time", summary["realtime_verdict"]))
    if w:
        aborted = bool(run.get("aborted"))
        partial = " (partial: aborted run)" if aborted else ""
        rows += [
            ("model", str(w["model"])),
            ("simulated", f"{w['sim_time_s']:.3f} s ({w['ticks']} ticks){partial}"),
        ]
        if w["fell"]:  # a fall before an abort is a fact; "no" for an aborted run is not
            rows.append(("fell", f"yes, at {w['fell_at_s']:.3f} s"))
        elif not aborted:
            rows.append(("fell", "no"))
        rows += [
            ("max pelvis tilt", f"{w['max_tilt_deg']:.2f} deg"),
            (
                "distance",
                f"{w['distance_m']:.3f} m forward, {w['lateral_drift_m']:+.3f} m lateral",
            ),
        ]
        if not aborted:
            rows.append(("stands at the end", "yes" if w["stands_at_end"] else "no"))
        rows += [
            (
                "max foot slip",
                f"{w['max_slip_mm']:.1f} mm over {len(w['slip_per_stance_mm'])} stances",
            ),
        ]
        if w.get("leg_tracking_rms_deg") is not None:
            rows.append(("leg tracking RMS", f"{w['leg_tracking_rms_deg']:.3f} deg"))
    for variant, res in summary.get("coupling", {}).items():
        a = res.get("all")
        if a:
            rows.append(
                (
                    f"coupling ({variant})",
                    f"k1 {a['k1']['k']:+.4f} m (R² {a['k1']['r2']:.3f}), "
                    f"k2 {a['k2']['k']:+.4f} m (R² {a['k2']['r2']:.3f}); paper's signs "
                    + ("hold" if a["paper_signs_hold"] else "do not hold"),
                )
            )
    z = summary.get("figures", {}).get("zmp", {}).get("numbers", {})
    if "fraction_margin_ge_10mm" in z:  # the summary's figure (robian_control.support)
        parts = [
            f"{100 * z[k]:.1f} % of the {what}"
            for k, what in (
                ("zmp_margin_share_cycles", "cycles"),
                ("zmp_margin_share_walk", "walk"),
            )
            if z.get(k) is not None
        ]
        parts.append(f"{100 * z['fraction_margin_ge_10mm']:.1f} % of the supported ticks")
        rows.append(
            (
                "ZMP margin",
                f"{', '.join(parts)} >= {1e3 * ZMP_MARGIN_M:.0f} mm inside the loaded soles' "
                f"outline (filtered true ZMP; min {1e3 * z['min_margin_m']:.1f} mm)",
            )
        )
    return rows


#: Rows of the comparison table: (label, walk summary key, format of the value).
_COMPARED = (
    ("fell at [s]", "fell_at_s", "{:.2f}"),
    ("distance [m]", "distance_m", "{:.3f}"),
    ("max tilt [deg]", "max_tilt_deg", "{:.1f}"),
    ("min height [%]", "min_height_ratio", "{:.0%}"),
    ("end speed [m/s]", "final_speed_mps", "{:.3f}"),
    ("max slip [mm]", "max_slip_mm", "{:.1f}"),
    ("tracking RMS [deg]", "leg_tracking_rms_deg", "{:.2f}"),
    ("ZMP >= 10 mm inside, cycles", "zmp_margin_share_cycles", "{:.0%}"),
    ("ZMP >= 10 mm inside, walk", "zmp_margin_share_walk", "{:.0%}"),
    ("stance knee [deg]", "stance_knee_max_deg", "{:.1f}"),
    ("stroke clamps [ticks]", "stroke_clamps", "{}"),
)


def _comparison_table(runs: dict[str, dict]) -> str:
    """HTML table: one column per run, the summary figures of _COMPARED as rows."""
    e = html.escape
    head = "".join(f"<th>{e(label)}</th>" for label in runs)
    rows = [f"<table><tr><th></th>{head}</tr>"]
    for name, key, fmt in _COMPARED:
        cells = []
        for w in runs.values():
            v = w.get(key)
            cells.append("no" if v is None and key == "fell_at_s" else "-" if v is None else
                         fmt.format(v))  # fmt: skip
        rows.append(f"<tr><th>{e(name)}</th>" + "".join(f"<td>{e(c)}</td>" for c in cells))
    rows.append("</table>")
    return "\n".join(rows)


def _prosthesis_table(pc: dict) -> str:
    """HTML: the prosthesis figures of both walks side by side with the check's verdicts
    (robian_control.prosthesis_check), and the RMS differences above the legs."""
    e = html.escape

    def num(v) -> str:
        return "-" if v is None else v if isinstance(v, str) else f"{v:.3g}"

    verdict = {True: "within", False: "OUTSIDE", None: "n/a"}
    rows = [
        f"<p>{e(pc['side'])} {e(pc['kind'])} prosthesis against the intact walk "
        f"<code>{e(pc['intact'])}</code>: "
        + e("within the tolerance" if pc["within_tolerance"] else "outside the tolerance")
        + f"; pelvis up to {pc['pelvis_off_mm']:.1f} mm off the intact walk's."
        # the balance it walked with (a report of a store made before has none)
        + (f" Balance: {e(pc['balance'])}." if pc.get("balance") else "")
        + "</p>",
        "<table><tr><th>figure</th><th>side</th><th>intact</th><th>with the prosthesis</th>"
        "<th>difference</th><th>tolerance</th><th>verdict</th></tr>",
    ]
    for v in pc["verdicts"]:
        rel = "" if v["relative"] is None else f" ({100 * v['relative']:+.0f} %)"
        cells = [v["label"], v["side"], num(v["intact"]), num(v["value"]),
                 num(v["difference"]) + rel, v["tolerance"], verdict[v["within"]]]  # fmt: skip
        rows.append("<tr>" + "".join(f"<td>{e(c)}</td>" for c in cells) + "</tr>")
    rows.append("</table>")
    rms = [f"{k} {v:.2f}" for k, v in pc["torso_wrench_rms"].items() if v is not None]
    names = {
        "rppp_slide_x": "forward slider",
        "rppp_slide_z": "vertical slider",
        "rppp_slide_y": "lateral slider",
    }
    sl = [f"{names.get(k, k)} {v:.1f} mm" for k, v in pc["slider_rms_mm"].items() if v is not None]
    rows.append(
        "<p>RMS differences until the first fall of either walk: torso wrench ("
        + e(str(pc.get("torso_wrench_topic")))
        + ") "
        + e(", ".join(rms) or "-")
        + " [N, N m]; sliders "
        + e(", ".join(sl) or "-")
        + ".</p>"
    )
    return "\n".join(rows)


def render_index(summary: dict) -> str:
    """index.html: the headline numbers, every figure with its caption, the skipped list."""
    e = html.escape
    parts = [
        "<!doctype html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>Robian report: {e(summary['bag'])}</title>",
        "<style>body{font-family:sans-serif;max-width:1200px;margin:auto;padding:1em}"
        "img{max-width:100%;border:1px solid #ccc}figure{margin:2em 0}"
        "figcaption{color:#333;margin-top:.4em}td,th{padding:2px 10px;text-align:left}"
        "code{background:#f4f4f4}</style></head><body>",
        f"<h1>Robian run report</h1><p>bag <code>{e(summary['bag'])}</code>, model "
        f"<code>{e(str(summary.get('model')))}</code>. Numbers: "
        '<a href="summary.json">summary.json</a>.</p>',
    ]
    rows = _headline(summary)
    if rows:
        parts.append("<table>")
        parts += [f"<tr><th>{e(k)}</th><td>{e(v)}</td></tr>" for k, v in rows]
        parts.append("</table>")
    runs = summary.get("comparison")
    if runs:
        parts += ["<h2>Runs compared</h2>", _comparison_table(runs)]
    pc = summary.get("prosthesis_comparison")
    if pc:
        parts += ["<h2>The prosthesis against the intact walk</h2>", _prosthesis_table(pc)]
    for name, fig in summary.get("figures", {}).items():
        parts.append(
            f'<figure id="{e(name)}"><h2>{e(fig.get("title", name))}</h2>'
            # linked to the full-size PNG: the page scales the wide figures (Fig. 8 is
            # 1800 px) down to 1200 px, where their labels read small
            f'<a href="{e(fig["file"])}"><img src="{e(fig["file"])}" '
            f'alt="{e(fig.get("title", name))}"></a>'
            f"<figcaption>{e(fig['caption'])}</figcaption></figure>"
        )
    skipped = summary.get("skipped", {})
    titles = summary.get("titles", {})
    if skipped:
        parts.append("<h2>Skipped</h2><ul>")
        parts += [f"<li><b>{e(titles.get(n, n))}</b>: {e(r)}</li>" for n, r in skipped.items()]
        parts.append("</ul>")
    parts.append("</body></html>\n")
    return "\n".join(parts)
