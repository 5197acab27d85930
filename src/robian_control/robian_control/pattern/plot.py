"""Figure of a retarget pattern: footprints, ZMP reference, plan ZMP and CoM from above,
CoM height, and the sagittal joint laws (matplotlib, Agg backend, no display needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from robian_control.pattern.retarget import RetargetedPattern


def plot_pattern(pattern: RetargetedPattern, path: str | Path, gait=None) -> Path:
    """Write the pattern's figure to path (PNG/PDF/SVG by suffix); returns the path.

    gait: optional human laws (robian_sim.gait.GaitLaws) drawn dashed under the robot's
    sagittal laws.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    p, g = pattern, pattern.geometry
    fig = plt.figure(figsize=(13, 9))
    ax = fig.add_subplot(3, 1, 1)
    for side, color in (("left", "tab:blue"), ("right", "tab:red")):
        xs = sorted({(f.x1, f.y1) for f in p.footsteps if f.side == side})
        f0 = p.feet[side].pos[0, :2]
        for x, y in [tuple(f0)] + xs:
            ax.add_patch(
                Rectangle(
                    (x + g.foot_center_x - g.foot_length / 2, y - g.foot_width / 2),
                    g.foot_length,
                    g.foot_width,
                    fill=False,
                    edgecolor=color,
                    label=f"{side} footprints" if (x, y) == tuple(f0) else None,
                )
            )
    ax.plot(p.zmp_ref_grid[:, 0], p.zmp_ref_grid[:, 1], "k--", lw=1, label="ZMP reference")
    ax.plot(p.zmp_plan[:, 0], p.zmp_plan[:, 1], "g", lw=1, label="plan ZMP (cart-table)")
    ax.plot(p.com_plan[:, 0], p.com_plan[:, 1], "m", lw=1.5, label="CoM plan")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="upper left", fontsize=7, ncol=5)
    r = p.report
    ax.set_title(
        f"retargeted pattern: {r['distance_m']:.3f} m, ZMP margin (single support) "
        f"{r['zmp_margin_single_min_m'] * 1e3:.1f} mm, stance knee <= "
        f"{r['stance_knee_max_deg']:.1f} deg"
    )
    ax = fig.add_subplot(3, 2, 3)
    ax.plot(p.t, p.com_plan[:, 2], label="CoM height")
    ax.plot(p.t, p.pelvis[:, 2], label="pelvis height")
    for _name, a, _b in p.stages:
        ax.axvline(a, color="0.8", lw=0.5)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("[m]")
    ax.legend(fontsize=7)
    ax = fig.add_subplot(3, 2, 4)
    ax.plot(p.t, p.zmp_ref_grid[:, 0] - p.com_plan[:, 0], label="ZMPref x - CoM x")
    ax.plot(p.t, p.zmp_ref_grid[:, 1], "k--", lw=1, label="ZMP ref y")
    ax.plot(p.t, p.zmp_plan[:, 1], "g", lw=1, label="plan ZMP y")
    ax.plot(p.t, p.com_plan[:, 1], "m", label="CoM y")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("[m]")
    ax.legend(fontsize=7)
    hum = None
    if gait is not None:
        tt = p.t
        hum = np.array([np.asarray(gait.evaluate(float(x))[0]) for x in tt])
        names = list(gait.joint_names)
    for k, (jn, j) in enumerate((("hip_pitch", 2), ("knee_pitch", 3), ("ankle_pitch", 4))):
        ax = fig.add_subplot(3, 3, 7 + k)
        for side, off, color in (("left", 0, "tab:blue"), ("right", 6, "tab:red")):
            ax.plot(p.t, np.degrees(p.q[:, off + j]), color=color, label=f"{side} robot")
            if hum is not None:
                ax.plot(
                    p.t,
                    np.degrees(hum[:, names.index(f"{side}_{jn}")]),
                    "--",
                    color=color,
                    lw=0.8,
                    label=f"{side} human",
                )
        ax.set_title(jn + " [deg]", fontsize=9)
        ax.set_xlabel("t [s]")
        if k == 0:
            ax.legend(fontsize=6)
    fig.subplots_adjust(hspace=0.45, wspace=0.25, left=0.06, right=0.98, top=0.95, bottom=0.06)
    out = Path(path)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
