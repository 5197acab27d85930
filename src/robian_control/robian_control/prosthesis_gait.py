"""What a prosthetist reads of a walk with a prosthesis: prosthetic against sound side.

Plain arrays in, figures out (evaluation.summarize feeds it from the bag). Per side, over its
complete stances (the load spans of one footprint, together at least MIN_STANCE_S, that
start and end inside the record: the initial and final double stances are no gait
stances; a foot is in swing only once it has been unloaded for MIN_SWING_S): the mean
stance time, the mean per-stance peak of the vertical ground reaction
(in body weights, over GRF_MEAN_S: the loading peak, not the landing's impact; the impact
peak, the largest sample, beside it), the mean step length (at each touchdown of the side,
how far its sole lands ahead of the other one's), the ankle pitch range over the gait, and
the ankle's push-off: the mean positive work per stance and the peak power of the ankle
moment (effort x velocity of the ankle pitch joint, as recorded in /joint_states).

The symmetry index is Robinson et al.'s (1987, "Use of force platform variables to quantify
the effects of chiropractic manipulation on gait symmetry", J Manipulative Physiol Ther
10:172-176), SI = 100 (P - S) / ((P + S) / 2) [%], P the prosthetic side's figure and S the
sound side's: 0 is symmetric, positive when the prosthetic side's is larger.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

#: A foot is in stance while its vertical load exceeds this share of body weight (as
#: evaluation.STANCE_LOAD_FRACTION's use) for at least MIN_STANCE_SAMPLES samples.
STANCE_LOAD_FRACTION = 0.05
MIN_STANCE_SAMPLES = 6
#: A stance ends only when the foot stays unloaded for at least this long [s]: a shorter dip
#: of the load under the threshold (a heel-to-forefoot roll-over, a chattering sole while
#: the other foot lands) is part of the stance, not a swing and a new stance. This is the
#: force-plate gait-event detection of a load threshold with a minimum duration (a time
#: hysteresis): e.g. pressR's pr_calc_gait_cycles (20 N threshold, minimum swing 100 ms,
#: minimum stance 200 ms, https://cttir.github.io/pressR/reference/pr_calc_gait_cycles.html).
#: human25's and robian16's swings last 0.3-0.45 s, their dips at most 70 ms (human25's
#: intact walk: 64 and 68 ms dips where its sole slid 2.6 cm back, then a 296 ms swing).
MIN_SWING_S = 0.1
#: A gait stance lasts at least this long [s] (about 0.6 s at the paper's 1 s cycle): the
#: few-tick touches of a foot that bounces or chatters before a fall are no stances.
MIN_STANCE_S = 0.1
#: Load spans of one foot whose soles start within this distance [m] of each other are one
#: stance (one footprint): a landing foot that bounces off for a few ticks, or unloads a
#: moment as the other lands (robian16's stiff sole does both), has not stepped.
FOOTPRINT_M = 0.02
#: The vertical ground reaction's peak is read on its mean over this window [s] (10 ticks
#: at 500 Hz, a moving mean whose response first vanishes at 50 Hz): the rigid soles' heel
#: strike is a spike of one tick (robian16: 2.3 to 5 BW against a loading peak of about 1.25
#: BW) whose height depends on how the touchdown falls between physics steps, so a per-sample
#: peak compares impacts that a millimetre of landing height changes (the ideal check's sound
#: side read 4.35 against 3.64 BW while the 20 ms peaks agree within 1 %). Gait labs read the
#: loading peak of force plates low-passed the same way; the impact peak is kept beside it.
GRF_MEAN_S = 0.02


def symmetry_index(prosthetic: float, sound: float) -> float | None:
    """Robinson's symmetry index [%] of a figure of the prosthetic and the sound side; None
    when either is not finite or their mean is zero."""
    mean = 0.5 * (prosthetic + sound)
    if not (math.isfinite(prosthetic) and math.isfinite(sound)) or mean == 0.0:
        return None
    return 100.0 * (prosthetic - sound) / mean


def footprints(spans: list[tuple[int, int]], x: np.ndarray) -> list[tuple[int, int]]:
    """spans (from load_spans) merged into stances: consecutive spans whose sole
    positions x [m] at their starts differ by less than FOOTPRINT_M are one stance, from the
    first one's start to the last one's end."""
    out: list[tuple[int, int]] = []
    for k0, k1 in spans:
        if out and abs(x[k0] - x[out[-1][0]]) < FOOTPRINT_M:
            out[-1] = (out[-1][0], k1)
        else:
            out.append((k0, k1))
    return out


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[(k0, k1)) spans of equal values of the boolean array mask, in order."""
    cuts = [0, *(np.flatnonzero(np.diff(mask.astype(np.int8))) + 1).tolist(), len(mask)]
    return [(a, b) for a, b in zip(cuts[:-1], cuts[1:], strict=True) if b > a]


def load_spans(
    load: np.ndarray, threshold: float, min_swing_samples: int = 0
) -> list[tuple[int, int]]:
    """[(k0, k1)) sample spans where load > threshold, those at the record's ends included.
    Loaded runs shorter than MIN_STANCE_SAMPLES (touches) are first dropped, then unloaded
    runs between two loaded ones shorter than min_swing_samples (dips, not swings) are
    bridged: a stance ends only after the foot has been unloaded for min_swing_samples
    samples (0: at once)."""
    if min_swing_samples < 0:
        raise ValueError(f"min_swing_samples {min_swing_samples} must be >= 0")
    loaded = np.asarray(load, dtype=float) > threshold
    n = len(loaded)
    for k0, k1 in _runs(loaded):
        if loaded[k0] and k1 - k0 < MIN_STANCE_SAMPLES:
            loaded[k0:k1] = False
    for k0, k1 in _runs(loaded):
        # only a dip between two loaded runs: the record's unloaded ends are no swing's
        if not loaded[k0] and 0 < k0 and k1 < n and k1 - k0 < min_swing_samples:
            loaded[k0:k1] = True
    return [(k0, k1) for k0, k1 in _runs(loaded) if loaded[k0]]


def ended(k1: int, n: int, min_swing_samples: int) -> bool:
    """Whether a stance whose load span ends at sample k1 [0, n) of a record of n samples has
    ended: the foot stayed unloaded for min_swing_samples samples inside the record. A
    shorter unloaded tail (a record cut at a fall a few ticks after the foot lost its load,
    the body tipping off it) may be a dip, as load_spans bridges inside the record: that
    stance's end is not known, so it is no complete stance."""
    return k1 + max(1, min_swing_samples) <= n


def complete_stances(
    load: np.ndarray, threshold: float, min_swing_samples: int = 0
) -> list[tuple[int, int]]:
    """load_spans' spans that start after the first sample and have ended before the
    record's end (ended: complete stances only)."""
    n = len(load)
    return [
        (k0, k1)
        for k0, k1 in load_spans(load, threshold, min_swing_samples)
        if 0 < k0 < k1 and ended(k1, n, min_swing_samples)
    ]


@dataclass
class SideGait:
    """Figures of one side (NaN where it had no complete stance)."""

    stances: int
    stance_time_s: float
    grf_peak_bw: float  # mean per-stance peak of the GRF_MEAN_S mean vertical GRF [BW]
    step_length_m: float
    ankle_min_deg: float
    ankle_max_deg: float
    push_off_work_j: float  # mean positive ankle work per stance [J]
    peak_ankle_power_w: float
    impact_peak_bw: float = float("nan")  # mean per-stance largest sample of the GRF [BW]

    @property
    def ankle_range_deg(self) -> float:
        """Ankle pitch excursion over the gait [deg]."""
        return self.ankle_max_deg - self.ankle_min_deg


def side_gait(
    t: np.ndarray,
    fz: np.ndarray,
    x: np.ndarray,
    other_x: np.ndarray,
    ankle: np.ndarray,
    ankle_velocity: np.ndarray,
    ankle_effort: np.ndarray,
    weight: float,
) -> SideGait:
    """One side's figures from samples at times t [s]: fz its vertical ground reaction [N],
    x and other_x the forward positions [m] of its sole and the other one's, ankle [rad],
    ankle_velocity [rad/s] and ankle_effort [N m] of its ankle pitch joint, weight the body
    weight [N] (> 0). The GRF peak is that of the mean over GRF_MEAN_S (impact_peak_bw: of
    the samples)."""
    if not weight > 0:
        raise ValueError(f"body weight {weight} N must be > 0")
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    swing = int(round(MIN_SWING_S / dt))
    loads = load_spans(fz, STANCE_LOAD_FRACTION * weight, swing)
    # footprints first, completeness after: a foot that lands, lifts and sets down again on
    # its footprint to stand until the record's end is in the final double stance; and a
    # stance counts only once its swing has lasted MIN_SWING_S (ended): a walk read until
    # its fall ends with the foot the body tipped off, whose stance the fall ended
    spans = [
        (k0, k1)
        for k0, k1 in footprints(loads, x)
        if 0 < k0 < k1 and ended(k1, len(t), swing) and t[k1 - 1] - t[k0] >= MIN_STANCE_S
    ]
    nan = float("nan")
    if not spans:
        return SideGait(0, nan, nan, nan, nan, nan, nan, nan)
    power = np.asarray(ankle_effort, dtype=float) * np.asarray(ankle_velocity, dtype=float)
    works, peaks = [], []
    for k0, k1 in spans:
        p = np.clip(power[k0:k1], 0.0, None)
        # trapezoidal rule on the positive part (J = W s)
        works.append(float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(t[k0:k1]))))
        peaks.append(float(power[k0:k1].max()))
    fz = np.asarray(fz, dtype=float)
    window = max(1, int(round(GRF_MEAN_S / dt)))

    def loading_peak(k0: int, k1: int) -> float:
        f = fz[k0:k1]
        n = min(window, len(f))  # a stance shorter than the window: its mean
        return float(np.max(np.convolve(f, np.full(n, 1.0 / n), mode="valid")))

    gait = slice(spans[0][0], spans[-1][1])  # the ankle over this side's gait, swings included
    a = np.degrees(np.asarray(ankle, dtype=float)[gait])
    return SideGait(
        stances=len(spans),
        stance_time_s=float(np.mean([t[k1 - 1] - t[k0] for k0, k1 in spans])),
        grf_peak_bw=float(np.mean([loading_peak(k0, k1) for k0, k1 in spans]) / weight),
        step_length_m=float(np.mean([x[k0] - other_x[k0] for k0, _ in spans])),
        ankle_min_deg=float(a.min()),
        ankle_max_deg=float(a.max()),
        push_off_work_j=float(np.mean(works)),
        peak_ankle_power_w=float(max(peaks)),
        impact_peak_bw=float(np.mean([np.max(fz[k0:k1]) for k0, k1 in spans]) / weight),
    )


#: The figures of SideGait whose symmetry index the summary gives.
SYMMETRY_FIGURES = ("stance_time_s", "grf_peak_bw", "step_length_m", "ankle_range_deg")


def prosthesis_figures(sides: dict[str, SideGait], prosthetic_side: str) -> dict:
    """{"side": prosthetic side, "prosthetic": {...}, "sound": {...}, "symmetry_pct":
    {figure: SI}} of the two sides' figures (plain numbers, for JSON)."""
    if prosthetic_side not in sides or len(sides) != 2:
        raise ValueError(f"prosthetic side {prosthetic_side!r} not among {sorted(sides)}")
    sound_side = next(s for s in sides if s != prosthetic_side)
    p, s = sides[prosthetic_side], sides[sound_side]

    def figures(g: SideGait) -> dict:
        return {**asdict(g), "ankle_range_deg": g.ankle_range_deg}

    return {
        "side": prosthetic_side,
        "prosthetic": figures(p),
        "sound": figures(s),
        "symmetry_pct": {
            k: symmetry_index(getattr(p, k), getattr(s, k)) for k in SYMMETRY_FIGURES
        },
    }


def fall_direction(quat_wxyz, prosthetic_side: str | None) -> dict:
    """Which way the pelvis was tilted at the fall: {"forward_deg": its tilt towards +x,
    "left_deg": towards +y [deg] (REP-103 world axes), "towards": e.g. "backward and to the
    prosthetic side (left)"}, from the pelvis orientation quaternion (w, x, y, z).
    prosthetic_side None (both legs intact): the side plainly, e.g. "to the left and forward"."""
    w, x, y, z = (float(v) for v in quat_wxyz)
    # the pelvis's up axis in the world (third column of the rotation matrix)
    up = np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])
    fwd = math.degrees(math.atan2(up[0], up[2]))
    left = math.degrees(math.atan2(up[1], up[2]))
    sagittal = "forward" if fwd > 0 else "backward"
    lateral_side = "left" if left > 0 else "right"
    which = "prosthetic" if lateral_side == prosthetic_side else "sound"
    lateral = (
        f"to the {lateral_side}"
        if prosthetic_side is None
        else f"to the {which} side ({lateral_side})"
    )
    main = sagittal if abs(fwd) >= abs(left) else lateral
    other = lateral if abs(fwd) >= abs(left) else sagittal
    return {"forward_deg": fwd, "left_deg": left, "towards": f"{main} and {other}"}


def summary_lines(fig: dict) -> list[str]:
    """The walk summary's lines of prosthesis_figures' dict (with fall_direction's "fall"
    when the walk fell)."""
    p, s, si = fig["prosthetic"], fig["sound"], fig["symmetry_pct"]

    def pct(k: str) -> str:
        return "n/a" if si[k] is None else f"{si[k]:+.1f} %"

    fall = fig.get("fall")
    fell = (
        [
            f"  fell           {fall['towards']} (pelvis tilt {fall['forward_deg']:+.0f} deg "
            f"forward, {fall['left_deg']:+.0f} deg left); figures before the fall"
        ]
        if fall
        else []
    )
    head = (
        f"prosthesis       {fig['side']}: {p['stances']} stances (sound {s['stances']}); "
        "prosthetic / sound, symmetry index"
    )
    if fig.get("balance"):  # the run's balance with its prosthesis (evaluation.summarize)
        fell = [*fell, f"  balance        {fig['balance']}"]
    if not p["stances"] and not s["stances"]:  # nothing to compare: say so in one line
        return [
            head,
            "  no complete stance on either side" + (" before the fall" if fall else ""),
            *fell,
        ]
    return [
        head,
        f"  stance time    {p['stance_time_s']:.3f} / {s['stance_time_s']:.3f} s, "
        f"{pct('stance_time_s')}",
        f"  GRF peak       {p['grf_peak_bw']:.2f} / {s['grf_peak_bw']:.2f} BW, "
        f"{pct('grf_peak_bw')} (over {1e3 * GRF_MEAN_S:.0f} ms; impact "
        f"{p['impact_peak_bw']:.2f} / {s['impact_peak_bw']:.2f} BW)",
        f"  step length    {p['step_length_m']:.3f} / {s['step_length_m']:.3f} m, "
        f"{pct('step_length_m')}",
        f"  ankle range    {p['ankle_min_deg']:+.1f}..{p['ankle_max_deg']:+.1f} / "
        f"{s['ankle_min_deg']:+.1f}..{s['ankle_max_deg']:+.1f} deg, {pct('ankle_range_deg')}",
        f"  push-off       {p['push_off_work_j']:.3f} / {s['push_off_work_j']:.3f} J per "
        f"stance, peak ankle power {p['peak_ankle_power_w']:.1f} / "
        f"{s['peak_ankle_power_w']:.1f} W",
        *fell,
    ]
