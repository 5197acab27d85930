"""The prosthetic foot's joint work: what its springs absorb and return (docs/prosthesis.md).

    .venv/bin/python bench/esr_energy.py BAG [BAG...] [--side left] [--window T0 T1]...

For each bag, the prosthetic side's ankle pitch and toe pitch (an ESR foot's forefoot hinge)
joint power, effort x velocity of /joint_states [W], integrated over each window [s] (default:
the launching, 1.2-2.4 s, and the whole walk until its fall or end): the positive work
(returned, J), the negative work (absorbed, J) and the peak power [W]; and the largest elastic
energy [J] in each spring, 1/2 k (q - q0)^2, from the bag's parameter file. A bag of the
intact walk gives its servo's work on the same joints. Then, per joint, the per-stance
figures of robian_control.prosthesis_gait with that joint in the ankle's place (complete
prosthetic stances until the fall): the positive work per stance [J] (the summary's
"push-off" for the ankle) and the peak power [W]. Prints markdown tables. Exit 0.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from robian_control import evaluation, prosthesis_gait
from robian_msgs_py import contract
from robian_msgs_py import convert as cv
from robian_msgs_py.decoded import read_decoded

#: The windows [s] without --window: the launching step (the passive sweep's, docs) and the
#: whole walk (None: to its fall or its end).
DEFAULT_WINDOWS = ((1.2, 2.4), (0.0, None))


def joint_series(bag: Path, names: tuple[str, ...]) -> dict[str, np.ndarray]:
    """Times [s] ('t') and, per joint of names, position [rad], velocity [rad/s] and effort
    [N m] arrays (keys NAME.q, NAME.qd, NAME.effort) of bag's /joint_states."""
    msgs = read_decoded(bag, {contract.JOINT_STATES.name})[contract.JOINT_STATES.name]
    t, rows = [], {f"{n}.{k}": [] for n in names for k in ("q", "qd", "effort")}
    for m in msgs:
        stamp, jn, q, qd, eff = cv.joint_state_arrays(m)
        t.append(stamp * 1e-9)
        for n in names:
            i = jn.index(n)
            rows[f"{n}.q"].append(q[i])
            rows[f"{n}.qd"].append(qd[i])
            rows[f"{n}.effort"].append(eff[i])
    return {"t": np.array(t), **{k: np.array(v) for k, v in rows.items()}}


def work(t: np.ndarray, power: np.ndarray, t0: float, t1: float) -> tuple[float, float, float]:
    """(positive work [J], negative work [J, <= 0], peak power [W]) of power [W] at times t
    [s] over [t0, t1] (trapezoidal rule on each signed part)."""
    k = (t >= t0) & (t <= t1)
    tt, p = t[k], power[k]
    if len(tt) < 2:
        return float("nan"), float("nan"), float("nan")
    dt = np.diff(tt)
    pos, neg = np.clip(p, 0.0, None), np.clip(p, None, 0.0)
    return (
        float(np.sum(0.5 * (pos[1:] + pos[:-1]) * dt)),
        float(np.sum(0.5 * (neg[1:] + neg[:-1]) * dt)),
        float(p.max()),
    )


def springs(bag: Path, side: str) -> dict[str, tuple[float, float]]:
    """Joint -> (stiffness [N m/rad], rest angle [rad]) of the bag's prosthesis springs."""
    pros = (evaluation.run_params(bag) or {}).get("prosthesis") or {}
    out = {}
    if pros.get("kind") in ("passive", "esr"):
        out[f"{side}_ankle_pitch"] = (float(pros["stiffness"]), float(pros["neutral"]))
    if pros.get("kind") == "esr":
        out[f"{side}_toe_pitch"] = (float(pros["toe_stiffness"]), float(pros["toe_rest"]))
    return out


def per_stance(bag: Path, side: str, joint: str, fell_at_s: float | None):
    """prosthesis_gait.SideGait of side with joint's state in the ankle's place: its
    push_off_work_j is joint's positive work per complete stance [J] (until fell_at_s [s])."""
    from robian_sim import sole_kinematics

    wanted = {
        contract.ODOM.name,
        contract.JOINT_STATES.name,
        contract.FOOT_CONTACT_LEFT.name,
        contract.FOOT_CONTACT_RIGHT.name,
        contract.ROBOT_DESCRIPTION.name,
    }
    msgs = read_decoded(bag, wanted)
    poses = sole_kinematics.sole_poses(msgs)
    by_stamp = {cv.time_to_ns(m.header.stamp): m for m in msgs[contract.JOINT_STATES.name]}
    n = poses.n if fell_at_s is None else int(np.searchsorted(poses.t, fell_at_s))
    states = [by_stamp[int(st)] for st in poses.stamps[:n]]
    j = list(states[0].name).index(joint)
    other = "right" if side == "left" else "left"
    fz = np.einsum("nj,nj->n", poses.rot[side][:n, 2, :], poses.wrench[side][:n, :3])
    return prosthesis_gait.side_gait(
        poses.t[:n],
        fz,
        poses.pos[side][:n, 0],
        poses.pos[other][:n, 0],
        np.array([m.position[j] for m in states]),
        np.array([m.velocity[j] for m in states]),
        np.array([m.effort[j] for m in states]),
        evaluation.body_weight(poses),
    )


def main() -> int:
    """Print the table of each bag's prosthetic-side joint work."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("bags", nargs="+", type=Path)
    ap.add_argument("--side", default="left", choices=contract.SIDES)
    ap.add_argument("--window", nargs=2, type=float, action="append", metavar=("T0", "T1"))
    args = ap.parse_args()
    joints = (f"{args.side}_ankle_pitch", f"{args.side}_toe_pitch")
    print(
        "| run | joint | window [s] | returned (+) [J] | absorbed (-) [J] | peak power [W] "
        "| largest spring energy [J] |"
    )
    print("|---|---|---|---|---|---|---|")
    stance_rows = []
    for bag in args.bags:
        s = evaluation.summarize(bag)
        for jn in joints:
            g = per_stance(bag, args.side, jn, s.fell_at_s)
            stance_rows.append(
                f"| {bag.name} | {jn} | {g.stances} | {g.push_off_work_j:.3f} | "
                f"{g.peak_ankle_power_w:.1f} |"
            )
        end = s.fell_at_s if s.fell_at_s is not None else float("inf")
        series = joint_series(bag, joints)
        t = series["t"]
        sp = springs(bag, args.side)
        windows = args.window or DEFAULT_WINDOWS
        for jn in joints:
            q = series[f"{jn}.q"]
            power = series[f"{jn}.effort"] * series[f"{jn}.qd"]
            for t0, t1 in windows:
                t1 = min(end, t[-1]) if t1 is None else min(t1, end)
                pos, neg, peak = work(t, power, t0, t1)
                k = (t >= t0) & (t <= t1)
                if jn in sp and k.any():
                    stiff, rest = sp[jn]
                    energy = f"{0.5 * stiff * float(np.max((q[k] - rest) ** 2)):.3f}"
                else:
                    energy = "-"
                print(
                    f"| {bag.name} | {jn} | {t0:.2f}-{t1:.2f} | {pos:.3f} | {neg:.3f} | "
                    f"{peak:.1f} | {energy} |"
                )
    print()
    print("| run | joint | complete stances | positive work per stance [J] | peak power [W] |")
    print("|---|---|---|---|---|")
    print("\n".join(stance_rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
