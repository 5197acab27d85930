"""The walk with a prosthesis beside the intact walk (`robian bag report BAG --compare INTACT`).

What the prosthesis changes above the legs: the torso wrench (the lower limbs' wrench on the
upper part at the embedding point) and the RPPP's moving masses against their strokes, both
walks over time, with the RMS of their differences; and
the prosthesis figures of both walks with the check's verdicts
(robian_control.prosthesis_check, the same tolerance as bench/prosthesis_check.py).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from robian_control import prosthesis_check
from robian_control.report.bag import BagData, FigureSkipped
from robian_control.report.common import _plt, _save, shade_stages
from robian_control.report.fig_human import SLIDERS
from robian_control.report.fig_rppp import _strokes
from robian_msgs_py import contract
from robian_sim.prosthesis import balance_description

#: The wrench components drawn and compared (the issue's: the embedding point's forces and
#: the two moments the RPPP must reproduce), as (column of the wrench, label, unit).
WRENCH = (
    (0, "Fx", "N"),
    (1, "Fy", "N"),
    (2, "Fz", "N"),
    (3, "Mx", "N m"),
    (4, "My", "N m"),
)

#: The torso wrench compared: the one measured in the walking manikin where both bags have
#: it (human25), else the embedded one. The embedded wrench (/torso/wrench, the GSE's
#: input) is the gait's upper-body laws on an upper body welded at the embedding point: it
#: needs no walk (robian_sim.torso_wrench_node), so no prosthesis can change it; on robian16
#: what a prosthesis changes above the legs shows in the RPPP's strokes.
WRENCH_TOPICS = (contract.TORSO_WRENCH_IN_WALK.name, contract.TORSO_WRENCH.name)

CAPTION = (
    "The walk with the prosthesis (solid) beside the intact walk (dashed, the first compared "
    "bag without a prosthesis): left, the wrench of the lower limbs on the upper part at the "
    "embedding point in the topic's frame (REP-103: x forward, y left, z up): measured in the "
    "walking manikin (/torso/wrench/in_walk) where both bags have it, else the embedded one "
    "(/torso/wrench, robian16's GSE input), which is the gait laws' on a welded upper body "
    "and the same in both walks by construction (an RMS difference of 0); right, the RPPP "
    "sliders' measured positions against their strokes "
    "(dash-dot). Each panel's title gives the RMS of the difference over the ticks both "
    "walks have, until the first fall of either (red dotted line; the numbers are in "
    "summary.json). The table above sets the prosthesis figures of both walks side by side "
    "with the tolerance of the ideal prosthesis check (the bench's prosthesis check, the "
    "same code)."
)


def intact_of(bags: list[Path]) -> Path | None:
    """The first of bags whose run had no prosthesis (its parameter file has none)."""
    for bag in bags:
        p = BagData(bag).run_params()
        if not (p and p.get("prosthesis")):
            return bag
    return None


def compare_prosthesis(bag: Path, intact: Path, out: Path) -> dict[str, Any]:
    """Write prosthesis_compare.png (the figure of CAPTION) of bag (a walk with a prosthesis)
    beside intact (the intact walk) into out; returns the numbers: side, the figures of both
    walks (prosthesis_check.figures), the verdicts against the tolerance and whether all are
    within it, the pelvis's largest distance [mm] from the intact walk's, and the RMS
    differences of the torso wrench [N, N m] and of the sliders [mm] (None where a bag lacks
    the topic). FigureSkipped when bag has no prosthesis."""
    data, ref = BagData(bag), BagData(intact)
    params = data.run_params()
    if not (params and params.get("prosthesis")):
        raise FigureSkipped(f"{bag}: the run has no prosthesis to compare with the intact walk")
    side = params["prosthesis"]["side"]
    f = prosthesis_check.figures(Path(bag), side)
    r = prosthesis_check.figures(Path(intact), side)
    ok, off = prosthesis_check.within(r, f, readable=True)
    mm, at = prosthesis_check.pelvis_off_mm(Path(intact), Path(bag))
    falls = [x for x in (f["fell_at_s"], r["fell_at_s"]) if x is not None]
    until = min(falls) if falls else None

    plt = _plt()
    fig, axes = plt.subplots(5, 2, figsize=(14, 12), sharex=True)
    t_end = max(float(data.odom().t[-1]), float(ref.odom().t[-1]))
    for ax in [*axes[:, 0], *axes[:3, 1]]:  # the two lower right panels hold the text
        shade_stages(ax, 0.0, t_end, label=ax is axes[0][0])
        ax.grid(alpha=0.3)
        if until is not None:
            ax.axvline(until, color="r", lw=0.8, ls=":")
    wrench_rms: dict[str, float | None] = {name: None for _, name, _ in WRENCH}
    topic = next((t for t in WRENCH_TOPICS if data.has(t) and ref.has(t)), None)
    if topic is not None:
        wa, wb = ref.wrench(topic), data.wrench(topic)
        rms = prosthesis_check.rms_differences(wa.stamps, wa.data["w"], wb.stamps, wb.data["w"],
                                               until)  # fmt: skip
        for (col, name, unit), ax in zip(WRENCH, axes[:, 0], strict=True):
            ax.plot(wb.t, wb.data["w"][:, col], color="C3", lw=1.0, label="with the prosthesis")
            ax.plot(wa.t, wa.data["w"][:, col], color="k", lw=0.9, ls="--", label="intact")
            ax.set_ylabel(f"{name} [{unit}]")
            ax.set_title(f"{topic} {name}: RMS difference {rms[col]:.2f} {unit}", fontsize=9)
            wrench_rms[name] = float(rms[col])
        axes[0][0].legend(fontsize=8, loc="upper right")
    else:
        axes[0][0].set_title(f"no {' or '.join(WRENCH_TOPICS)} in both bags", fontsize=9)
    slider_rms: dict[str, float | None] = {name: None for name, _ in SLIDERS}
    strokes = _strokes(data)
    ja, jb = ref.joint_states(), data.joint_states()
    for (name, label), ax in zip(SLIDERS, axes[:3, 1], strict=True):
        if name not in ja.names or name not in jb.names:
            ax.axis("off")  # human25: no moving masses to draw
            ax.text(0.0, 0.5, f"no {label.split(' (')[0]}: the model has no RPPP", fontsize=9,
                    transform=ax.transAxes)  # fmt: skip
            continue
        qa = ja.data["q"][:, [ja.names.index(name)]]
        qb = jb.data["q"][:, [jb.names.index(name)]]
        rms = prosthesis_check.rms_differences(ja.stamps, qa, jb.stamps, qb, until)[0]
        slider_rms[name] = float(1e3 * rms)
        ax.plot(jb.t, 1e3 * qb[:, 0], color="C3", lw=1.0)
        ax.plot(ja.t, 1e3 * qa[:, 0], color="k", lw=0.9, ls="--")
        lo, hi = strokes.get(name, (np.nan, np.nan))
        for b in (lo, hi):
            ax.axhline(1e3 * b, color="0.3", lw=0.9, ls="-.")
        ax.set_ylabel(f"{label} [mm]")
        ax.set_title(f"{label.split(' (')[0]}: RMS difference {1e3 * rms:.1f} mm", fontsize=9)
    for ax in axes[3:, 1]:
        ax.axis("off")
    axes[3][1].text(
        0.0,
        0.9,
        "\n".join(
            [
                f"prosthesis: {side}, {params['prosthesis']['kind']}",
                f"balance: {balance_description(params)}",
                f"pelvis: up to {mm:.1f} mm off the intact walk's"
                + ("" if at is None else f" (1 cm at {at:.2f} s)"),
                "ideal check: "
                + ("within the tolerance" if ok else "outside:\n  " + "\n  ".join(off)),
            ]
        ),
        fontsize=9,
        va="top",
        wrap=True,
        transform=axes[3][1].transAxes,
    )
    axes[-1][0].set_xlabel("t [s]")
    axes[2][1].set_xlabel("t [s]")
    fig.suptitle(
        f"{Path(bag).name} with its prosthesis beside the intact walk {Path(intact).name}"
    )
    _save(fig, out / "prosthesis_compare.png")
    return {
        "bag": str(bag),
        "intact": str(intact),
        "side": side,
        "kind": params["prosthesis"]["kind"],
        "balance": balance_description(params),
        "figures": {"intact": r, "prosthesis": f},
        "verdicts": prosthesis_check.verdicts(r, f),
        "within_tolerance": ok,
        "outside": off,
        "pelvis_off_mm": mm,
        "pelvis_1cm_off_at_s": at,
        "compared_until_s": until,
        "torso_wrench_topic": topic,
        "torso_wrench_rms": wrench_rms,
        "slider_rms_mm": slider_rms,
    }
