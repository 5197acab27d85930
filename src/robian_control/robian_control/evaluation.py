"""The honest outcome of a walk, computed from its bag (no ROS, no DDS).

Ground truth (/odom) is allowed here and only here: evaluation is not
control. The figures follow docs/architecture.md, 'Stability criteria': a fall is robian_sim.fall's
criterion (the pelvis tilted or sunk), applied to the recorded /odom; foot slip is
the horizontal travel of a sole while it is loaded (per stance).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from robian_control import prosthesis_gait
from robian_control.support import (
    ZMP_MARGIN_M,
    margin_series,
    margin_share,
    sole_outline,
    zmp_margin,
)
from robian_control.zmp import ZMP_CUTOFF_HZ, LowPass
from robian_msgs_py import contract, realtime
from robian_msgs_py import convert as cv
from robian_msgs_py.decoded import read_decoded
from robian_msgs_py.physics import GRAVITY_MPS2
from robian_sim import models, sole_kinematics
from robian_sim.fall import STANDING_SPEED_MPS, final_speed, is_fallen, tilt_rad
from robian_sim.gait import load_gait
from robian_sim.gait.schedule import stage_span
from robian_sim.loads import STANCE_LOAD_BW
from robian_sim.params import load_params
from robian_sim.prosthesis import balance_description
from robian_sim.sole_kinematics import SolePoses

__all__ = ["ZMP_MARGIN_M", "margin_share", "sole_outline"]  # re-exported: support's figure

#: A foot carrying more than this fraction of body weight is in stance (robian_sim.loads).
STANCE_LOAD_FRACTION = STANCE_LOAD_BW
#: A stance lasts at least this many samples (shorter: contact flicker).
MIN_STANCE_SAMPLES = 5
#: The established cycles of the paper's schedule [s] (section II: 2.4-4.8 s).
CYCLES_S = stage_span("cycles")
#: The walk, launching to the end of stopping [s] (stance knee flexion).
WALK_S = stage_span("launching", "stopping")
#: The file in a bag directory where `robian walk` writes how the run ended (RunState).
RUN_STATE_FILE = contract.RUN_STATE_FILE
#: A real-time run with more late ticks or deadline misses than this share of its ticks is
#: not a real-time result (docs/architecture.md, 'Real time').
REALTIME_MISS_LIMIT = 0.01


@dataclass
class RunState:
    """How a run ended: "completed" (the schedule ran to its end, fallen or not) or "aborted".

    reason: why it was aborted ("" when completed), e.g. "zmp_controller died (SIGKILL)";
    node: the node that ended it, if one did; exit: its exit status ("SIGKILL", "exit
    status 1"); sim_time_s: the run's sim time [s] when it was aborted (None: unknown);
    clock: "lockstep" | "realtime" | "" (unknown); source: where this was read
    (RUN_STATE_FILE, or the bag's /robian/run_state when the file is absent).
    """

    state: str = "completed"
    reason: str = ""
    node: str | None = None
    exit: str | None = None
    sim_time_s: float | None = None
    clock: str = ""
    source: str = RUN_STATE_FILE

    @property
    def aborted(self) -> bool:
        """True unless the run completed."""
        return self.state != "completed"

    def line(self) -> str:
        """The summary's first line: "completed" or "ABORTED at 3.21 s sim: why"."""
        if not self.aborted:
            return "completed"
        at = "" if self.sim_time_s is None else f" at {self.sim_time_s:.2f} s sim"
        return f"ABORTED{at}: {self.reason or 'reason unknown'}"

    def no_verdict(self) -> str:
        """The text that stands where the walk verdict would be, for an aborted run."""
        at = "" if self.sim_time_s is None else f" at {self.sim_time_s:.2f} s"
        return f"no verdict: the run was aborted{at}; the figures are of the part that ran"


def write_run_state(bag: Path, rs: RunState) -> Path:
    """Write rs to bag/RUN_STATE_FILE (YAML); its path.

    A file beside the MCAP rather than a message in it: the launcher writes it after the
    recorder has gone (killed, or closed on "aborted"), and /robian/run_state is a
    contract topic whose values (contract.RUN_STATES) the nodes compare as they are.
    """
    import yaml

    bag = Path(bag)
    bag.mkdir(parents=True, exist_ok=True)
    d = asdict(rs)
    d.pop("source")
    if d["sim_time_s"] is not None:
        d["sim_time_s"] = round(d["sim_time_s"], 6)  # the ticks' ns, not float noise
    path = bag / RUN_STATE_FILE
    path.write_text(yaml.safe_dump(d, sort_keys=False))
    return path


def run_params(bag: Path) -> dict | None:
    """The parameter file the run of bag loaded (contract.RUN_PARAMS_FILE beside it, as
    `robian walk` writes for another body), None for the shipped one; ParameterError
    naming the file when it is damaged."""
    bag = Path(bag)
    path = (bag if bag.is_dir() else bag.parent) / contract.RUN_PARAMS_FILE
    return load_params(path) if path.is_file() else None


def read_run_state(bag: Path, msgs: dict | None = None) -> RunState:
    """How the run of bag ended: bag/RUN_STATE_FILE, else the bag's own evidence.

    Without the file (a --composed run, a bag from another tool or an older robian walk):
    the last /robian/run_state "done" is completed; "aborted" is aborted, with sim_node's
    last error report as the reason when there is one; none at all (a recorder that died,
    a truncated bag) is aborted: nothing says the run reached its end. msgs: the bag's
    decoded /robian/run_state, /diagnostics and /clock if already read.
    """
    bag = Path(bag)
    path = bag / RUN_STATE_FILE if bag.is_dir() else bag.parent / RUN_STATE_FILE
    if path.is_file():
        import yaml

        try:
            d = yaml.safe_load(path.read_text()) or {}
        except yaml.YAMLError as exc:
            return RunState("aborted", f"{path} is unreadable: {exc}", source=str(path))
        known = {k: d[k] for k in ("state", "reason", "node", "exit", "clock") if k in d}
        rs = RunState(**{k: str(v) for k, v in known.items()}, source=RUN_STATE_FILE)
        if d.get("sim_time_s") is not None:
            rs.sim_time_s = float(d["sim_time_s"])
        return rs
    if msgs is None:
        wanted = {contract.RUN_STATE.name, contract.DIAGNOSTICS.name, contract.CLOCK.name}
        msgs = read_decoded(bag, wanted)
    source = contract.RUN_STATE.name
    states = [m.data for m in msgs.get(contract.RUN_STATE.name, [])]
    final = [s for s in states if s in contract.RUN_STATE_FINAL]
    clock = msgs.get(contract.CLOCK.name, [])
    end = cv.time_to_ns(clock[-1].clock) * 1e-9 if clock else None
    if final and final[-1] == "done":
        return RunState("completed", source=source)
    if final:
        errors = [
            s.message
            for d in msgs.get(contract.DIAGNOSTICS.name, [])
            for s in d.status
            if s.name == "sim_node" and _level(s.level) == 2 and s.message
        ]
        reason = f"sim_node: {errors[-1]}" if errors else "run_state aborted"
        return RunState("aborted", reason, "sim_node" if errors else None, None, end, "", source)
    reason = "the bag ends before the run did (no run_state done or aborted)"
    return RunState("aborted", reason, sim_time_s=end, source=source)


def timing_of(msgs: dict) -> dict[str, dict[str, str]]:
    """Per node, its last run figures in decoded msgs' /diagnostics (realtime.py's)."""
    diags = msgs.get(contract.DIAGNOSTICS.name, [])
    statuses = [item for d in diags for item in cv.diagnostic_values(d).items()]
    return realtime.timing_from_diagnostics(statuses)


def _level(level: int | bytes) -> int:
    """A DiagnosticStatus level as an int (rclpy gives the byte field as bytes)."""
    return level[0] if isinstance(level, bytes) else int(level)


def realtime_verdict(
    timing: dict[str, dict[str, str]], ticks: int | None = None, clock: str = ""
) -> str | None:
    """ "NOT a real-time result: ..." when a real-time run did not hold real time, else None.

    timing: per node its run figures (robian_msgs_py.realtime.timing_from_diagnostics);
    ticks: the run's control ticks (for sim_node's late-tick share; else its run_ticks);
    clock: the run's clock mode ("" : real time if sim_node reported real-time figures).
    Late ticks (sim_node), deadline misses or skipped ticks (any controller: a tick it
    never answered, since it answered a newer one) above REALTIME_MISS_LIMIT of the ticks
    make the verdict; lockstep runs have none (no deadlines to hold).
    """
    sim = timing.get("sim_node", {})
    real_time = clock == "realtime" or (clock == "" and "run_rtf" in sim)
    if not real_time:
        return None
    parts = []
    for name in realtime.CONTROLLERS:
        v = timing.get(name, {})
        n, missed = int(v.get("run_ticks", 0) or 0), int(v.get("run_deadline_misses", 0) or 0)
        if n > 0 and missed / n > REALTIME_MISS_LIMIT:
            parts.append(f"{name} missed {100 * missed / n:.0f} % of its deadlines")
        skipped = int(v.get("skipped_ticks", 0) or 0)
        seen = n + skipped  # answered + skipped: the robot ticks it got inputs of
        if seen > 0 and skipped / seen > REALTIME_MISS_LIMIT:
            parts.append(f"{name} skipped {100 * skipped / seen:.0f} % of the ticks")
    late = int(sim.get("late_ticks", 0) or 0)
    n = ticks or int(sim.get("run_ticks", 0) or 0)
    if n > 0 and late / n > REALTIME_MISS_LIMIT:
        parts.append(f"robot late on {100 * late / n:.0f} % of ticks")
    if not parts:
        return None
    return "NOT a real-time result: " + ", ".join(parts)


@dataclass
class WalkSummary:
    """Figures of one run (SI units; angles in degrees).

    run: how the run ended; for an aborted run fell and stands_at_end are None (no
    verdict) and the other figures are of the part that ran.
    """

    run: RunState = field(default_factory=RunState)
    #: "NOT a real-time result: ..." for a real-time run that did not hold it (else None)
    realtime_verdict: str | None = None
    model: str = ""
    sim_time_s: float = 0.0
    ticks: int = 0
    fell: bool | None = False
    fell_at_s: float | None = None
    max_tilt_deg: float = 0.0
    min_height_ratio: float = 1.0
    distance_m: float = 0.0
    lateral_drift_m: float = 0.0
    final_speed_mps: float = 0.0
    stands_at_end: bool | None = False
    slip_per_stance_mm: list[float] = field(default_factory=list)
    max_slip_mm: float = 0.0
    leg_tracking_rms_deg: float | None = None
    rppp_range_m: dict[str, list[float]] = field(default_factory=dict)
    real_time_factor: float | None = None
    wall_time_s: float | None = None
    #: share of the established cycles' ticks with the filtered ZMP >= ZMP_MARGIN_M inside
    #: the outline of the loaded sole(s); over the whole walk (WALK_S) too
    zmp_margin_share_cycles: float | None = None
    zmp_margin_share_walk: float | None = None
    #: largest |actuator torque| [N m] (leg joints) and its joint
    peak_leg_torque_nm: dict[str, float] = field(default_factory=dict)
    #: largest knee flexion of a loaded leg during the walk (WALK_S) [deg]
    stance_knee_max_deg: float | None = None
    #: executed sagittal laws against the human ones over the established cycles:
    #: {"hip_pitch"|"knee_pitch"|"ankle_pitch": {"corr": mean r, "rms_deg": mean RMS}}
    human_likeness: dict[str, dict[str, float]] = field(default_factory=dict)
    stroke_clamps: int | None = None
    #: with a prosthesis (the run's parameter file): prosthesis_gait.prosthesis_figures
    prosthesis: dict = field(default_factory=dict)
    extras: dict[str, float] = field(default_factory=dict)
    #: time series behind the figures, for plots (not in to_dict): "t" [s] (the /odom
    #: ticks), "tilt_deg", "height_ratio", "x_m"; "zmp_t" [s] and "zmp_margin_m" (NaN: no
    #: ZMP or no loaded sole)
    series: dict[str, np.ndarray] = field(default_factory=dict, repr=False, compare=False)

    def to_dict(self) -> dict:
        """Plain dict for JSON (without the series)."""
        d = asdict(self)
        d.pop("series", None)
        d["run"].pop("source", None)
        d["run"]["aborted"] = self.run.aborted
        return d

    def lines(self) -> list[str]:
        """Human-readable summary lines: the run's state first, then the verdict (none for an
        aborted run), then the figures (partial for an aborted run)."""
        out = [f"run              {self.run.line()}"]
        if self.run.aborted:
            out.append(f"verdict          {self.run.no_verdict()}")
        if self.realtime_verdict:
            out.append(f"real time        {self.realtime_verdict}")
        partial = " (partial: aborted run)" if self.run.aborted else ""
        out += [
            f"model            {self.model}",
            f"simulated        {self.sim_time_s:.3f} s ({self.ticks} ticks){partial}",
        ]
        if self.real_time_factor is not None:
            out.append(f"real-time factor {self.real_time_factor:.2f} (sim_node, from tick 0)")
        if self.wall_time_s is not None:
            out.append(f"wall time        {self.wall_time_s:.2f} s including start-up")
        if self.fell:  # a fall before an abort is a fact; "no" would be a verdict
            before = " (before the abort)" if self.run.aborted else ""
            out.append(f"fell             YES at {self.fell_at_s:.3f} s{before}")
        elif not self.run.aborted:
            out.append("fell             no")
        out += [
            f"pelvis           max tilt {self.max_tilt_deg:.1f} deg, min height "
            f"{100 * self.min_height_ratio:.0f} % of standing",
            f"distance         {self.distance_m:.3f} m forward, {self.lateral_drift_m:+.3f} m "
            "lateral",
            f"at the end       speed {self.final_speed_mps:.3f} m/s"
            + (
                " (at the abort)"
                if self.run.aborted
                else ", " + ("standing" if self.stands_at_end else "NOT standing still")
            ),
            f"foot slip        max {self.max_slip_mm:.1f} mm over "
            f"{len(self.slip_per_stance_mm)} stances",
        ]
        if self.leg_tracking_rms_deg is not None:
            out.append(f"leg tracking     RMS {self.leg_tracking_rms_deg:.2f} deg")
        for k, (lo, hi) in self.rppp_range_m.items():
            out.append(f"{k:<16} {lo:+.3f} .. {hi:+.3f}")
        if self.stroke_clamps is not None:
            # the share too: the goal is a law that keeps inside the strokes (<= 2 % clamped)
            share = f" ({100 * self.stroke_clamps / self.ticks:.1f} %)" if self.ticks > 0 else ""
            out.append(f"stroke clamps    {self.stroke_clamps} control ticks{share}")
        if self.zmp_margin_share_cycles is not None:
            out.append(
                f"ZMP margin       >= {ZMP_MARGIN_M * 1e3:.0f} mm inside the sole(s): "
                f"{100 * self.zmp_margin_share_cycles:.0f} % of the cycles, "
                f"{100 * (self.zmp_margin_share_walk or 0):.0f} % of the walk"
            )
        if self.peak_leg_torque_nm:
            j, v = max(self.peak_leg_torque_nm.items(), key=lambda kv: kv[1])
            out.append(f"peak leg torque  {v:.1f} N m ({j})")
        if self.stance_knee_max_deg is not None:
            out.append(f"stance knee      max {self.stance_knee_max_deg:.1f} deg")
        if self.human_likeness:
            out.append(
                "human-likeness   "
                + ", ".join(
                    f"{k.split('_')[0]} r={v['corr']:+.2f} ({v['rms_deg']:.0f} deg RMS)"
                    for k, v in self.human_likeness.items()
                )
            )
        if self.prosthesis:
            out += prosthesis_gait.summary_lines(self.prosthesis)
        for k, v in self.extras.items():
            out.append(f"{k:<16} {v:.4g}")
        return out


def summarize(
    bag: Path, model_kind: str | None = None, stages=None, prosthetic_side: str | None = None
) -> WalkSummary:
    """WalkSummary of the run recorded in bag; stages: the run's schedule (a GaitLaws.stages,
    for its cycles and walk windows; None: the paper's, schedule.STAGES); prosthetic_side:
    "left" | "right", the side whose figures an intact run's prosthesis figures give as
    "prosthetic" (the intact walk beside a walk with a prosthesis; None: only a run with a
    prosthesis in its parameter file has them, on that prosthesis's side)."""
    wanted = {
        contract.ODOM.name,
        contract.JOINT_STATES.name,
        contract.FOOT_CONTACT_LEFT.name,
        contract.FOOT_CONTACT_RIGHT.name,
        contract.LEG_COMMAND.name,
        contract.RPPP_COMMAND.name,
        contract.DIAGNOSTICS.name,
        contract.RUN_STATE.name,
        contract.CLOCK.name,
        contract.ROBOT_DESCRIPTION.name,
    }
    msgs = read_decoded(bag, wanted)
    s = WalkSummary(run=read_run_state(bag, msgs))
    odom = msgs.get(contract.ODOM.name, [])
    if not odom:
        raise ValueError(f"bag {str(bag)!r} has no {contract.ODOM.name}: cannot evaluate a walk")
    t = np.array([cv.time_to_ns(m.header.stamp) * 1e-9 for m in odom])
    pos = np.array([cv.odometry_arrays(m)[0] for m in odom])
    quat = np.array([cv.odometry_arrays(m)[1] for m in odom])
    vel = np.array([cv.odometry_arrays(m)[2] for m in odom])
    tilt = tilt_rad(quat)
    h0 = pos[0, 2]
    ratio = pos[:, 2] / h0
    s.sim_time_s = float(t[-1] - t[0])
    s.ticks = len(t) - 1
    s.max_tilt_deg = float(np.degrees(tilt.max()))
    s.min_height_ratio = float(ratio.min())
    fallen = is_fallen(tilt, pos[:, 2], h0)
    if fallen.any():
        s.fell = True
        s.fell_at_s = float(t[np.argmax(fallen)])
    s.distance_m = float(pos[-1, 0] - pos[0, 0])
    s.lateral_drift_m = float(pos[-1, 1] - pos[0, 1])
    s.final_speed_mps = final_speed(t, vel)
    s.stands_at_end = (not s.fell) and s.final_speed_mps < STANDING_SPEED_MPS
    if s.run.aborted:  # no verdict on a run that stopped early: it might have fallen later
        s.stands_at_end = None
        s.fell = True if s.fell else None
    s.series.update(t=t, tilt_deg=np.degrees(tilt), height_ratio=ratio, x_m=pos[:, 0] - pos[0, 0])

    js = msgs.get(contract.JOINT_STATES.name, [])
    if model_kind is None and js:
        model_kind = "robian16" if "rppp_yaw" in js[0].name else "human25"
    s.model = model_kind or ""
    if js and model_kind:
        poses = _sole_poses(model_kind, odom, js, msgs)
        _foot_slip(s, poses)
        _tracking(s, js, msgs.get(contract.LEG_COMMAND.name, []))
        _rppp_ranges(s, js)
        params = run_params(bag)
        _zmp_and_legs(s, poses, js, stages, params)
        # the prosthesis's side, else the side an intact run is read on as "prosthetic"
        side = ((params or {}).get("prosthesis") or {}).get("side", prosthetic_side)
        if side is not None:
            s.prosthesis = prosthesis_summary(poses, js, side, s.fell_at_s)
            balance = balance_description(params)
            if balance is not None:  # the run had a prosthesis: say how it was balanced
                s.prosthesis["balance"] = balance
            if s.fell_at_s is not None:  # which way it fell, against the prosthesis's side
                k = int(np.argmax(t >= s.fell_at_s))
                s.prosthesis["fall"] = prosthesis_gait.fall_direction(quat[k], side)
    for d in msgs.get(contract.DIAGNOSTICS.name, []):
        vals = cv.diagnostic_values(d).get("zmp_controller")
        if vals and "stroke_clamps" in vals:
            s.stroke_clamps = int(vals["stroke_clamps"])
    for d in msgs.get(contract.DIAGNOSTICS.name, []):
        vals = cv.diagnostic_values(d).get("sim_node")
        if vals and "real_time_factor" in vals:
            s.real_time_factor = float(vals["real_time_factor"])
    s.realtime_verdict = realtime_verdict(timing_of(msgs), s.ticks, s.run.clock)
    return s


def body_weight(poses: SolePoses) -> float:
    """Body weight [N] of the model that ran (its mass times the models' g)."""
    return poses.mass * GRAVITY_MPS2


def _sole_poses(kind: str, odom: list, js: list, msgs: dict) -> SolePoses:
    """The soles tick by tick (robian_sim.sole_kinematics) for the slip and ZMP figures.

    kind: the model that ran, rebuilt if the bag has no /robot_description; odom, js:
    msgs' /odom and /joint_states (the ticks all four state topics share are used).
    """
    del odom, js  # read from msgs, paired by stamp
    model = None
    if not msgs.get(contract.ROBOT_DESCRIPTION.name):
        model = models.build_model(kind)
    return sole_kinematics.sole_poses(msgs, model)


def stance_spans(
    load: np.ndarray, threshold: float, min_samples: int = MIN_STANCE_SAMPLES
) -> list[tuple[int, int]]:
    """[(k0, k1)) index spans where load > threshold for at least min_samples samples."""
    loaded = np.asarray(load) > threshold
    spans = []
    k, n = 0, len(loaded)
    while k < n:
        if not loaded[k]:
            k += 1
            continue
        j = k
        while j < n and loaded[j]:
            j += 1
        if j - k >= min_samples:
            spans.append((k, j))
        k = j
    return spans


def stance_slips_mm(poses: SolePoses) -> list[float]:
    """Slip per stance [mm]: the horizontal travel of each sole site while it is loaded
    (left foot's stances first, then the right's)."""
    slips = []
    threshold = STANCE_LOAD_FRACTION * body_weight(poses)
    for side in contract.SIDES:
        # more than 5 ticks: flickers of a few ticks are no stance
        for k, j in stance_spans(poses.wrench[side][:, 2], threshold, min_samples=6):
            track = poses.pos[side][k:j, :2]
            slips.append(float(np.max(np.linalg.norm(track - track[0], axis=1))) * 1e3)
    return slips


def prosthesis_summary(
    poses: SolePoses, js: list, side: str, fell_at_s: float | None = None
) -> dict:
    """prosthesis_gait's figures of a walk with a prosthesis on side: the vertical ground
    reaction in the world frame, the soles' forward positions and the ankle pitch joints'
    state at the ticks of poses (js: the run's /joint_states); a walk that fell at
    fell_at_s [s] is read until then (the ground reactions of a body on the floor are no
    gait's)."""
    by_stamp = {cv.time_to_ns(m.header.stamp): m for m in js}
    n = poses.n if fell_at_s is None else int(np.searchsorted(poses.t, fell_at_s))
    states = [by_stamp[int(st)] for st in poses.stamps[:n]]
    return prosthesis_of_arrays(
        poses,
        list(states[0].name),
        np.array([m.position for m in states]),
        np.array([m.velocity for m in states]),
        np.array([m.effort for m in states]),
        side,
        fell_at_s,
    )


def prosthesis_of_arrays(
    poses: SolePoses,
    names: list[str],
    pos: np.ndarray,
    vel: np.ndarray,
    eff: np.ndarray,
    side: str,
    fell_at_s: float | None = None,
) -> dict:
    """prosthesis_summary's figures from the joints' states tick by tick (the bag's
    /joint_states or a study's trace of a composed run: one implementation for both):
    names, the joints; pos [rad], vel [rad/s], eff [N m], (ticks, joints) arrays at the
    first ticks of poses (at least until fell_at_s [s], where the figures stop)."""
    n = poses.n if fell_at_s is None else int(np.searchsorted(poses.t, fell_at_s))
    pos, vel, eff = pos[:n], vel[:n], eff[:n]
    sides = {}
    for sd in contract.SIDES:
        other = "right" if sd == "left" else "left"
        # ground-on-foot force in the world: the sole frame's rotated by the sole's pose
        fz = np.einsum("nj,nj->n", poses.rot[sd][:n, 2, :], poses.wrench[sd][:n, :3])
        a = names.index(f"{sd}_ankle_pitch")
        sides[sd] = prosthesis_gait.side_gait(
            poses.t[:n],
            fz,
            poses.pos[sd][:n, 0],
            poses.pos[other][:n, 0],
            pos[:, a],
            vel[:, a],
            eff[:, a],
            body_weight(poses),
        )
    return prosthesis_gait.prosthesis_figures(sides, side)


def _foot_slip(s: WalkSummary, poses: SolePoses) -> None:
    """Slip per stance: horizontal travel of each sole site while it is loaded."""
    slips = stance_slips_mm(poses)
    s.slip_per_stance_mm = slips
    s.max_slip_mm = max(slips) if slips else 0.0


def _tracking(s: WalkSummary, js: list, cmds: list) -> None:
    """RMS leg tracking error: command of tick k against the measured state of tick k+1."""
    if not cmds:
        return
    by_stamp = {cv.time_to_ns(m.header.stamp): m for m in js}
    stamps = sorted(by_stamp)
    nxt = dict(zip(stamps[:-1], stamps[1:], strict=True))
    errs = []
    for c in cmds:
        st, names, q, _, _ = cv.joint_trajectory_arrays(c)
        if st not in nxt:
            continue
        meas = by_stamp[nxt[st]]
        idx = {n: i for i, n in enumerate(meas.name)}
        errs.append([q[i] - meas.position[idx[n]] for i, n in enumerate(names)])
    if errs:
        s.leg_tracking_rms_deg = float(np.degrees(np.sqrt(np.mean(np.square(errs)))))


def _rppp_ranges(s: WalkSummary, js: list) -> None:
    names = list(js[0].name)
    for j in contract.RPPP_JOINTS:
        if j in names:
            i = names.index(j)
            v = [m.position[i] for m in js]
            s.rppp_range_m[j] = [float(min(v)), float(max(v))]


def sole_margin(feet: dict, weight: float, outline: np.ndarray, lowpass: LowPass) -> float:
    """The headline ZMP margin [m] at one tick (robian_control.support.zmp_margin) with
    this module's load threshold: a sole carrying more than STANCE_LOAD_FRACTION of the
    body weight weight [N] supports. feet: {side: FootWrench}; outline: sole_outline()."""
    return zmp_margin(feet, STANCE_LOAD_FRACTION * weight, outline, lowpass)


def zmp_margins(poses: SolePoses, params: dict | None = None) -> np.ndarray:
    """The headline ZMP margin [m] at every tick of poses (NaN: no ZMP or no loaded sole):
    the one definition the summary and the report use (robian_control.support). params:
    the run's parameter file (run_params; None: the shipped body), for its sole outline."""
    return margin_series(
        poses.t,
        poses.pos,
        poses.rot,
        poses.wrench,
        STANCE_LOAD_FRACTION * body_weight(poses),
        sole_outline(poses.kind, params),
        ZMP_CUTOFF_HZ,
    )


def _zmp_and_legs(
    s: WalkSummary, poses: SolePoses, js: list, stages=None, params: dict | None = None
) -> None:
    """ZMP margin shares, peak leg torques, stance knee flexion and human-likeness.

    The margin is robian_control.support's headline figure (zmp_margins): the true ZMP
    from the recorded foot wrenches at the soles placed by forward kinematics, low-passed
    like zmp_controller's, against the loaded soles' outline of the model that ran. The
    windows are those of stages (None: CYCLES_S and WALK_S, the paper's schedule).
    """
    cycles_s = CYCLES_S if stages is None else stage_span("cycles", stages=stages)
    walk_s = WALK_S if stages is None else stage_span("launching", "stopping", stages=stages)
    n = poses.n
    if n < 2:
        return
    by_stamp = {cv.time_to_ns(m.header.stamp): m for m in js}
    js = [by_stamp[int(st)] for st in poses.stamps]  # the ticks the soles are placed at
    names = list(js[0].name)
    weight = body_weight(poses)
    t = poses.t
    margin = zmp_margins(poses, params)
    knee = {side: names.index(f"{side}_knee_pitch") for side in contract.SIDES}
    knee_max = -np.inf
    for k in range(n):
        for side in contract.SIDES:
            w = poses.wrench[side][k]
            if w[2] > STANCE_LOAD_FRACTION * weight and walk_s[0] <= t[k] <= walk_s[1]:
                knee_max = max(knee_max, float(js[k].position[knee[side]]))
    s.series.update(zmp_t=t, zmp_margin_m=margin)
    s.zmp_margin_share_cycles = margin_share(t, margin, cycles_s)
    s.zmp_margin_share_walk = margin_share(t, margin, walk_s)
    if np.isfinite(knee_max):
        s.stance_knee_max_deg = math.degrees(knee_max)
    legs = [names.index(j) for j in contract.LEG_JOINTS]
    eff = np.array([np.asarray(js[k].effort)[legs] for k in range(n) if len(js[k].effort)])
    if len(eff):
        peak = np.abs(eff).max(axis=0)
        s.peak_leg_torque_nm = {
            j: float(v) for j, v in zip(contract.LEG_JOINTS, peak, strict=True)
        }
    _human_likeness(s, t, np.array([js[k].position for k in range(n)]), names, cycles_s)


#: The sagittal joints paired with the human laws (their suffixes, pelvis to foot).
HUMAN_JOINTS = ("hip_pitch", "knee_pitch", "ankle_pitch")


@dataclass(frozen=True)
class HumanPairing:
    """The walked sagittal angles paired with the normative human laws they copy, tick by
    tick over each established cycle: the one pairing behind the summary's human-likeness
    and the report's figure of it.

    t: (N,) [s] the paired ticks, cycle after cycle; cycle: (N,) the cycle of each tick
    (0, 1, ...); walked, human: "left_hip_pitch" ... -> (N,) [rad], in the joint
    coordinates (contract.py's signs); corr, rms_deg: the same keys -> one value per cycle
    (Pearson r, and the RMS difference [deg]).
    """

    t: np.ndarray
    cycle: np.ndarray
    walked: dict[str, np.ndarray]
    human: dict[str, np.ndarray]
    corr: dict[str, list[float]]
    rms_deg: dict[str, list[float]]

    def joint(self, name: str) -> dict[str, float]:
        """One joint's ("left_knee_pitch") mean r and RMS [deg] over the cycles."""
        return {
            "corr": float(np.mean(self.corr[name])),
            "rms_deg": float(np.mean(self.rms_deg[name])),
        }

    def summary(self) -> dict[str, dict[str, float]]:
        """Per joint suffix ("hip_pitch"): {"corr": mean r, "rms_deg": mean RMS [deg]} over
        the cycles and both legs (WalkSummary.human_likeness)."""
        n = len(next(iter(self.corr.values()), []))
        out: dict[str, dict[str, float]] = {}
        for j in HUMAN_JOINTS:
            # cycle by cycle, left then right: the order the figure has always averaged in
            keys = [f"{side}_{j}" for side in contract.SIDES]
            out[j] = {
                "corr": float(np.mean([self.corr[k][c] for c in range(n) for k in keys])),
                "rms_deg": float(np.mean([self.rms_deg[k][c] for c in range(n) for k in keys])),
            }
        return out


def human_pairing(
    t: np.ndarray,
    q: np.ndarray,
    names: list[str],
    cycles_s: tuple[float, float] = CYCLES_S,
) -> HumanPairing | None:
    """Pair the executed sagittal laws with the normative human laws (robian_sim.gait).

    t: (N,) tick times [s]; q: (N, J) joint positions [rad] in the order of names;
    cycles_s: the established cycles' window (start, end) [s], cut into whole gait periods.
    None if the human laws cannot be loaded or no whole period has 10 ticks (a run that
    ends before the cycles).
    """
    try:
        gait = load_gait("normative")
    except Exception:  # noqa: BLE001 - no gait laws, no human-likeness figure
        return None
    gn = list(gait.joint_names)
    period = float(gait.period)
    # the laws of the run's schedule: after the paper's two cycles the default stops
    gait = gait.with_cycles(max(1, round((cycles_s[1] - cycles_s[0]) / period)))
    keys = [f"{side}_{j}" for side in contract.SIDES for j in HUMAN_JOINTS]
    ts, cyc = [], []
    walked: dict[str, list[np.ndarray]] = {k: [] for k in keys}
    human: dict[str, list[np.ndarray]] = {k: [] for k in keys}
    corr: dict[str, list[float]] = {k: [] for k in keys}
    rms: dict[str, list[float]] = {k: [] for k in keys}
    c, k = cycles_s[0], 0
    while c + period <= cycles_s[1] + 1e-9:
        w = (t >= c) & (t < c + period)
        if w.sum() < 10:
            break
        qh = np.array([np.asarray(gait.evaluate(float(x))[0]) for x in t[w]])
        ts.append(t[w])
        cyc.append(np.full(int(w.sum()), k))
        for name in keys:
            a = q[w, names.index(name)]
            b = qh[:, gn.index(name)]
            walked[name].append(a)
            human[name].append(b)
            corr[name].append(
                float(np.corrcoef(a, b)[0, 1]) if a.std() > 0 and b.std() > 0 else 0.0
            )
            rms[name].append(math.degrees(float(np.sqrt(np.mean((a - b) ** 2)))))
        c += period
        k += 1
    if not ts:
        return None
    return HumanPairing(
        t=np.concatenate(ts),
        cycle=np.concatenate(cyc),
        walked={n: np.concatenate(v) for n, v in walked.items()},
        human={n: np.concatenate(v) for n, v in human.items()},
        corr=corr,
        rms_deg=rms,
    )


def _human_likeness(
    s: WalkSummary,
    t: np.ndarray,
    q: np.ndarray,
    names: list[str],
    cycles_s: tuple[float, float] = CYCLES_S,
) -> None:
    """Correlation and RMS difference of the executed sagittal laws with the normative
    human laws (human_pairing), per established cycle (in cycles_s [s]) and leg, averaged."""
    pairing = human_pairing(t, q, names, cycles_s)
    if pairing is not None:
        s.human_likeness = pairing.summary()
