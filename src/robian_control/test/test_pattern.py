"""The retargeted walking pattern: what it must show, on robian16 in MuJoCo.

One pattern is built per module (about 2 s) from the built-in normative human gait
and the real robian16 model; each test checks one requirement against quantities
recomputed here (MuJoCo forward kinematics, the cart-table ZMP from the planned CoM,
finite differences), not against the planner's own report.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from robian_control.pattern import (
    PatternError,
    PlanOptions,
    WalkParams,
    human_likeness,
    plot_pattern,
    retarget,
)
from robian_control.pattern.footsteps import rect_margin
from robian_control.pattern.geometry import robian16_geometry
from robian_control.pattern.ik import rot_y
from robian_control.pattern.retarget import support_phases
from robian_msgs_py.contract import LEG_JOINTS
from robian_sim.gait import load_gait
from robian_sim.models.builder import build_model

G = 9.80665


@pytest.fixture(scope="module")
def gait():
    return load_gait("normative", model="robian16")


@pytest.fixture(scope="module")
def pattern(gait):
    return retarget(gait=gait)


@pytest.fixture(scope="module")
def model():
    return build_model("robian16")


def _put(model, data, pelvis, q):
    """robian16 at an upright pelvis position and leg angles, everything else at qpos0."""
    data.qpos[:] = model.qpos0
    data.qpos[0:3] = pelvis
    data.qpos[3:7] = (1, 0, 0, 0)
    for name, v in zip(LEG_JOINTS, q, strict=True):
        data.qpos[model.jnt_qposadr[model.joint(name).id]] = v
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)


def test_footsteps_walk_far_enough(pattern):
    # A walk goes >= 1.0 m forward; the prototype walked a half step, 4 x 0.25 m, a closing step.
    final = [pattern.feet[s].pos[-1, 0] for s in ("left", "right")]
    assert min(final) >= 1.0
    assert abs(final[0] - final[1]) < 1e-9  # the closing step sets the feet side by side
    lifts = [f.t_lift for f in pattern.footsteps]
    assert len(lifts) == 6 and all(np.diff(lifts) > 0.5)
    # the feet start under the hips (the simulator's standing posture); each foot's first
    # step sets it on its line, step_width apart (robot feet 0.08 m wide, 0.10 m apart)
    width = pattern.feet["left"].pos[:, 1] - pattern.feet["right"].pos[:, 1]
    assert width[0] == pytest.approx(pattern.geometry.hip_spacing)
    assert width[-1] == pytest.approx(pattern.params.step_width)
    first_left = [f for f in pattern.footsteps if f.side == "left"][0]
    assert np.allclose(width[pattern.t >= first_left.t_land], pattern.params.step_width)


def test_plan_zmp_inside_footprints(pattern):
    # The plan's own ZMP: cart-table model from the planned CoM, recomputed here.
    t, c = pattern.t, pattern.com_plan
    dt = t[1] - t[0]
    cdd = np.gradient(np.gradient(c, dt, axis=0), dt, axis=0)
    zmp = c[:, :2] - c[:, 2:3] * cdd[:, :2] / (G + cdd[:, 2:3])
    ph = support_phases(pattern)
    worst = np.inf
    for side in ("left", "right"):
        m = ph == side
        assert m.sum() > 100
        worst = min(worst, rect_margin(zmp[m], pattern.feet[side].pos[m], pattern.geometry).min())
    assert worst >= 0.020, f"ZMP only {worst * 1e3:.1f} mm inside the stance sole"
    # Double stance (positioning, standing): inside the hull of both soles.
    m = ph == "double"
    g = pattern.geometry
    cx = (pattern.feet["left"].pos[m, 0] + pattern.feet["right"].pos[m, 0]) / 2 + g.foot_center_x
    assert np.all(np.abs(zmp[m, 0] - cx) < g.foot_length / 2 - 0.02)
    assert np.all(np.abs(zmp[m, 1]) < g.hip_spacing / 2 + g.foot_width / 2 - 0.02)


def test_ik_reproduces_planned_feet_in_mujoco(pattern, model):
    # Forward kinematics of the real model at the joint laws vs the planned foot poses,
    # on the plan grid and between its samples (the spline the player evaluates).
    data = mujoco.MjData(model)
    t = np.r_[pattern.t[::7], pattern.t[3:-1:11] + 0.5 * (pattern.t[1] - pattern.t[0])]
    pos_err, ang_err = 0.0, 0.0
    for tt in t:
        q, _, _ = pattern.evaluate(float(tt))
        pel = pattern.pelvis_position(float(tt))
        _put(model, data, pel, q)
        for side in ("left", "right"):
            f = pattern.feet[side]
            want_p = np.array([np.interp(tt, pattern.t, f.pos[:, k]) for k in range(3)])
            want_r = rot_y(np.interp(tt, pattern.t, f.pitch))
            bid = model.body(f"{side}_foot").id
            pos_err = max(pos_err, np.linalg.norm(data.xpos[bid] - want_p))
            rel = data.xmat[bid].reshape(3, 3).T @ want_r
            ang_err = max(ang_err, math.acos(min(1.0, (np.trace(rel) - 1) / 2)))
    assert pos_err < 1e-3, f"foot position error {pos_err * 1e3:.2f} mm"
    assert math.degrees(ang_err) < 0.5, f"foot orientation error {math.degrees(ang_err):.2f} deg"


def test_whole_body_com_follows_plan(pattern, model):
    data = mujoco.MjData(model)
    err = 0.0
    for i in range(0, len(pattern.t), 5):
        _put(model, data, pattern.pelvis[i], pattern.q[i])
        com = data.subtree_com[model.body("pelvis").id]
        err = max(err, np.linalg.norm(com - pattern.com_plan[i]))
    assert err < 0.005, f"whole-body CoM {err * 1e3:.2f} mm off the plan"


def _stance_knee_deg(pattern) -> float:
    walk = (pattern.t >= 1.2) & (pattern.t <= 6.0)
    knee = -np.inf
    for side, j in (("left", 3), ("right", 9)):
        m = walk & pattern.feet[side].contact
        knee = max(knee, pattern.q[m, j].max())
    return math.degrees(knee)


def test_humanlike_variant_keeps_the_stance_knee_within_35_deg(gait, model):
    # The 35 deg target holds for the more human-like variant too (45 deg heel rise, 10 deg
    # toe-up landing), which does not walk on robian16 (measured).
    from robian_control.pattern import HUMANLIKE
    from robian_control.pattern.retarget import params_from_gait
    from robian_control.pattern.wholebody import MujocoCoM

    p = retarget(
        gait=gait,
        params=params_from_gait(gait, robian16_geometry(), base=HUMANLIKE),
        options=PlanOptions(knee_max=math.radians(35.0)),
        com_model=MujocoCoM(model, LEG_JOINTS),
    )
    assert _stance_knee_deg(p) <= 35.0
    assert p.params.toe_off_pitch > math.radians(30.0)


def test_stance_knee_and_varying_height(pattern):
    assert _stance_knee_deg(pattern) <= 35.0  # the human-likeness target
    # human-like: the CoM height varies with the gait (not a crouched constant)
    z = pattern.com_plan[(pattern.t >= 2.4) & (pattern.t <= 4.8), 2]
    assert np.ptp(z) > 0.01
    # and the knees never reach the straight-knee singularity (after the start blend)
    assert pattern.q[pattern.t >= 1.0][:, [3, 9]].min() > math.radians(5.0)


def test_starts_from_the_simulators_standing_posture(pattern, model):
    from robian_sim.models import standing_state

    qpos, _ = standing_state(model)
    want = [qpos[model.jnt_qposadr[model.joint(n).id]] for n in LEG_JOINTS]
    q, qd, _ = pattern.evaluate(0.0)
    assert np.allclose(q, want, atol=1e-9) and np.allclose(qd, 0.0)


def test_continuity_at_stage_boundaries(pattern):
    eps = 1e-7
    for name, a, b in pattern.stages:
        for tb in (a, b):
            if not 0.0 < tb < pattern.t_end:
                continue
            q0, qd0, _ = pattern.evaluate(tb - eps)
            q1, qd1, _ = pattern.evaluate(tb + eps)
            assert np.max(np.abs(q1 - q0)) < 1e-5, name
            assert np.max(np.abs(qd1 - qd0)) < 1e-3, name
    # qd and qdd are the derivatives of q (central differences at random times)
    rng = np.random.default_rng(1)
    h = 1e-5
    for tt in rng.uniform(0.1, pattern.t_end - 0.1, 50):
        qm, _, _ = pattern.evaluate(tt - h)
        qp, _, _ = pattern.evaluate(tt + h)
        _, qd, _ = pattern.evaluate(tt)
        assert np.allclose((qp - qm) / (2 * h), qd, atol=1e-3)
    # at rest at both ends, held beyond them
    for tt in (0.0, pattern.t_end, pattern.t_end + 1.0):
        _, qd, qdd = pattern.evaluate(tt)
        assert np.allclose(qd, 0.0) and np.allclose(qdd, 0.0)
    assert pattern.joint_names == LEG_JOINTS


def test_swing_feet_touch_down_at_rest_and_clear_the_ground(pattern):
    g = pattern.geometry
    dt = pattern.t[1] - pattern.t[0]
    for f in pattern.footsteps:
        traj = pattern.feet[f.side]
        k = int(round(f.t_land / dt))
        # C2 touch-down: over the last 5 ms the foot moves well under 5 mm/s (a foot
        # arriving at its mean swing speed of ~1 m/s would move 1000 times more)
        assert np.linalg.norm(traj.pos[k] - traj.pos[k - 1]) / dt < 0.005
        assert np.allclose(traj.pos[k : k + 3], traj.pos[k])
        sw = (pattern.t > f.t_lift) & (pattern.t < f.t_land)
        # the rear sole (heel to toe joint) stays above the ground in swing
        sole = np.full(sw.sum(), np.inf)
        for x in (g.foot_center_x - g.foot_length / 2, g.pivot_x):
            z = (
                traj.pos[sw, 2]
                - x * np.sin(traj.pitch[sw])
                - g.ankle_height * np.cos(traj.pitch[sw])
            )
            sole = np.minimum(sole, z)
        assert sole.min() > -1e-4
        # the sole's lowest point clears the ground by about the planned clearance
        assert sole.max() >= 0.9 * pattern.params.clearance


def test_human_likeness_reported_per_cycle(pattern, gait):
    hl = human_likeness(pattern, gait)
    assert {k.split("/")[0] for k in hl} == {"cycle1", "cycle2"}
    for side in ("left", "right"):
        for c in ("cycle1", "cycle2"):
            # the sagittal hip law keeps the human's shape
            assert hl[f"{c}/{side}_hip_pitch"]["corr"] > 0.7
            assert hl[f"{c}/{side}_knee_pitch"]["corr"] > 0.4
            assert all(np.isfinite(v["rms_deg"]) for v in hl.values())


def test_bad_input_names_the_limit(model):
    # com_model and start_posture given: no model build per call (keeps the test fast)
    from robian_control.pattern.wholebody import MujocoCoM

    kw = {"com_model": MujocoCoM(model, LEG_JOINTS), "start_posture": None}
    with pytest.raises(PatternError, match=r"step_length = 0\.500 m .*reach"):
        retarget(params=WalkParams(step_length=0.5), **kw)
    with pytest.raises(PatternError, match="required: 20 mm inside"):
        retarget(
            # short steps with little double support: the CoM cannot swing far enough
            params=WalkParams(
                step_time=0.45, double_support=0.08, step_length=0.3, pre_swing=0.02
            ),
            options=PlanOptions(knee_max=math.radians(80.0)),
            **kw,
        )
    with pytest.raises(PatternError, match="pre_swing"):
        retarget(params=WalkParams(step_time=0.3), **kw)
    with pytest.raises(PatternError, match="stance knee at most 25 deg"):
        retarget(options=PlanOptions(knee_max=math.radians(25.0)), **kw)


def test_plot_writes_a_figure(pattern, gait, tmp_path):
    out = plot_pattern(pattern, tmp_path / "pattern.png")
    assert out.stat().st_size > 20_000


def test_csv_export_round_trips(pattern, tmp_path):
    from robian_control.pattern.export import write_csv

    path = write_csv(pattern, tmp_path / "laws.csv", rate=100.0)
    with open(path) as f:
        header = f.readline().strip().split(",")
    rows = np.loadtxt(path, delimiter=",", skiprows=1)
    assert header[0] == "t" and header[1] == f"q_{LEG_JOINTS[0]}" and header[-1] == "stage"
    assert rows.shape == (int(round(pattern.t_end * 100)) + 1, len(header))
    i = 321
    q, qd, _ = pattern.evaluate(float(rows[i, 0]))
    assert np.allclose(rows[i, 1:13], q, atol=1e-8)
    assert np.allclose(rows[i, 13:25], qd, atol=1e-6)
    assert sorted(set(rows[:, -1])) == [0, 1, 2, 3, 4]


def test_open_loop_stands_through_positioning_and_weight_shift(pattern):
    # as the feasibility prototype: open loop it is expected to fall once walking; it must at least
    # stand.
    from robian_control.pattern.feasibility import run_open_loop

    r = run_open_loop(pattern, duration=1.8)
    assert r.t_fall is None and r.max_tilt_deg < 3.0
    assert r.max_leg_torque < 50.0  # the 2 N m/kg cap of the model (50 N m at 25 kg)


def test_timing_and_steps_come_from_the_human_laws(model):
    from robian_control.pattern import max_step_length
    from robian_control.pattern.wholebody import MujocoCoM

    slow = load_gait("normative", model="robian16", period=1.4)
    p = retarget(
        gait=slow,
        com_model=MujocoCoM(model, LEG_JOINTS),
        start_posture=None,
        options=PlanOptions(knee_max=math.radians(40.0)),  # 35.3 deg at 0.7 s steps
    )
    assert p.params.step_time == pytest.approx(0.7)
    assert [name for name, _, _ in p.stages] == [st.name for st in slow.stages]
    assert p.stages[2][1] == pytest.approx(slow.cycle_start)
    # the human step on Robian's legs is longer than the legs reach within 35 deg of
    # stance knee flexion, so the plan caps it
    f = p.report["human_features"]
    tight = PlanOptions(knee_max=math.radians(35.0))
    assert f["step_length"] > max_step_length(p.geometry, tight) > p.params.step_length
    assert p.report["zmp_margin_single_min_m"] >= 0.02


def test_multibody_second_pass_puts_the_whole_robots_zmp_in_the_soles(pattern, model):
    # The cart-table plan ignores the swinging legs' angular momentum: MuJoCo's inverse
    # dynamics puts the whole robot's ZMP centimetres away. Kajita's second pass fixes it.
    from robian_control.pattern.multibody import multibody_zmp
    from robian_control.pattern.wholebody import MujocoCoM

    assert pattern.report["zmp_multibody_vs_cart_table_max_m"] > 0.02
    p2 = retarget(
        com_model=MujocoCoM(model, LEG_JOINTS),
        start_posture=None,
        options=PlanOptions(multibody_passes=2),
    )
    zmb = multibody_zmp(model, LEG_JOINTS, p2.t, p2.pelvis, p2.q)
    ph = support_phases(p2)
    worst = min(
        rect_margin(zmb[ph == s], p2.feet[s].pos[ph == s], p2.geometry).min()
        for s in ("left", "right")
    )
    assert worst >= 0.02


def test_swing_forward_share_lands_the_foot_vertically():
    from dataclasses import replace

    from robian_control.pattern import PlanOptions
    from robian_control.pattern.footsteps import WalkParams, foot_trajectories, plan_footsteps
    from robian_control.pattern.geometry import PatternError, robian16_geometry
    from robian_control.pattern.retarget import validate_params

    geom = robian16_geometry()
    base = replace(WalkParams(), toe_off_pitch=0.0, heel_strike_pitch=0.0)
    t = np.arange(0.0, 7.2, 0.005)
    for share in (1.0, 0.8):
        p = replace(base, swing_forward_share=share)
        steps, start = plan_footsteps(p, geom)
        feet = foot_trajectories(t, steps, start, p, geom)
        f = steps[2]  # an established step
        pos = feet[f.side].pos
        t_fwd = f.t_lift + share * (f.t_land - f.t_lift)
        done = (t >= t_fwd) & (t <= f.t_land)
        # from t_fwd on the ankle is over its landing spot and only descends
        assert np.allclose(pos[done, 0], f.x1, atol=1e-9)
        before = (t > f.t_lift) & (t < t_fwd - 0.02)
        assert np.all(pos[before, 0] < f.x1 - 1e-6)
        # the last 20 % of the swing: still moving forward with the default, not with 0.8
        late = (t > f.t_lift + 0.8 * (f.t_land - f.t_lift) + 0.01) & (t < f.t_land - 0.01)
        dx = np.ptp(pos[late, 0])
        assert (dx > 0.01) if share == 1.0 else (dx < 1e-9)
    with pytest.raises(PatternError, match="swing_forward_share"):
        validate_params(replace(base, swing_forward_share=0.3), geom, PlanOptions())


def test_stop_and_stand_zmp_back_move_only_the_stopping_references():
    from dataclasses import replace

    from robian_control.pattern.footsteps import (
        DEFAULT_STAGES,
        WalkParams,
        plan_footsteps,
        zmp_reference,
    )
    from robian_control.pattern.geometry import PatternError, robian16_geometry

    geom = robian16_geometry()
    base = WalkParams()
    steps, start = plan_footsteps(base, geom)
    t = np.arange(0.0, 7.2, 0.005)
    ref0 = zmp_reference(t, steps, start, base, geom)
    ref = zmp_reference(
        t, steps, start, replace(base, stop_zmp_back=0.03, stand_zmp_back=0.02), geom
    )
    stop0, stop1 = next((a, b) for name, a, b in DEFAULT_STAGES if name == "stopping")
    closing = steps[-1]
    assert closing.t_lift >= stop0 and all(f.t_lift < stop0 for f in steps[:-1])
    # up to the last landing of the cycles the reference is the same to the bit
    before = t <= steps[-2].t_land
    assert np.array_equal(ref[before], ref0[before])
    # over the closing step's single support: 30 mm behind the stance sole's centre, in x only
    ss = (t >= closing.t_lift) & (t <= closing.t_land)
    stance_x = closing.x1 + geom.foot_center_x  # the closing step lands beside the stance foot
    assert np.allclose(ref[ss, 0], stance_x - 0.03, atol=1e-12)
    assert np.allclose(ref[ss, 0], ref0[ss, 0] - 0.03, atol=1e-12)
    assert np.array_equal(ref[:, 1], ref0[:, 1])
    # standing: 20 mm behind the point between the soles' centres
    stand = t >= stop1
    assert np.allclose(ref[stand, 0], ref0[stand, 0] - 0.02, atol=1e-12)
    for name in ("stop_zmp_back", "stand_zmp_back"):
        with pytest.raises(PatternError, match=name):
            zmp_reference(t, steps, start, replace(base, **{name: -0.01}), geom)


def test_human_blend_moves_only_the_sagittal_joints_it_is_given(gait, pattern):
    """PlanOptions.human_blend: weight 1 in mid-swing of the established cycles is the
    human law itself; stance samples, the other joints and the time outside the cycles
    (and their ramps) keep the ZMP-consistent plan; a bad weight is refused with its
    value."""
    from robian_control.pattern.retarget import SAGITTAL, blend_human

    t, q = pattern.t, pattern.q
    swing = {side: ~pattern.feet[side].contact for side in ("left", "right")}
    out = blend_human(t, q, gait, pattern.stages, (1.0, 1.0, 0.0), 0.3, swing=swing)
    c0, c1 = next((a, b) for name, a, b in pattern.stages if name == "cycles")
    outside = (t <= c0 - 0.3) | (t >= c1 + 0.3)
    assert np.array_equal(out[outside], q[outside])
    names = list(gait.joint_names)
    for i, side in enumerate(("left", "right")):
        stance = ~swing[side]
        cols = slice(6 * i, 6 * i + 6)
        assert np.array_equal(out[stance, cols], q[stance, cols])
        knee = 6 * i + SAGITTAL["knee_pitch"]
        ankle = 6 * i + SAGITTAL["ankle_pitch"]
        assert np.array_equal(out[:, ankle], q[:, ankle])  # weight 0: untouched
        # the middle of each swing of the cycles: the human law
        d = np.diff(np.concatenate([[0], swing[side].astype(int), [0]]))
        mids = [
            (a + b) // 2
            for a, b in zip(np.where(d == 1)[0], np.where(d == -1)[0], strict=True)
            if c0 < t[a] and t[b - 1] < c1
        ]
        assert mids
        for k in mids:
            human = np.asarray(gait.evaluate(float(t[k]))[0])[names.index(f"{side}_knee_pitch")]
            assert out[k, knee] == pytest.approx(human, abs=1e-12)
            assert abs(q[k, knee] - human) > math.radians(1.0)  # the blend did something
    with pytest.raises(PatternError, match=r"\[0, 1\], got \(1\.5"):
        PlanOptions(human_blend=(1.5, 0.0, 0.0))


def test_swing_window_ramps_in_and_out_over_their_own_times():
    """human_blend_swing_ramp as a pair (after the lift-off, before the touchdown): each
    ramp spans its own time from 0 to 1, 1 between them, 0 in stance; one value is both;
    a ramp <= 0 is refused with its value."""
    from robian_control.pattern.retarget import _swing_window

    dt = 0.005
    t = np.round(np.arange(0.0, 1.0 + dt / 2, dt), 9)
    swing = (t >= 0.2) & (t <= 0.7)  # lift-off at 0.2 s, touchdown at 0.7 s
    w = _swing_window(t, swing, (0.1, 0.2))
    assert np.all(w[~swing] == 0.0)
    rising = w[(t > 0.2) & (t < 0.3)]
    falling = w[(t > 0.5) & (t < 0.7)]
    assert np.all(np.diff(rising) > 0) and np.all(np.diff(falling) < 0)
    assert np.all(rising < 1.0) and np.all(falling < 1.0)
    assert np.allclose(w[(t >= 0.3) & (t <= 0.5)], 1.0)
    # the same ramp both ways is the scalar's
    assert np.array_equal(_swing_window(t, swing, (0.1, 0.1)), _swing_window(t, swing, 0.1))
    with pytest.raises(
        PatternError, match=r"human_blend_swing_ramp must be > 0 s.*\(0\.1, 0\.0\)"
    ):
        PlanOptions(human_blend_swing_ramp=(0.1, 0.0))


def test_swing_ankle_follows_the_human_law_only_where_the_sole_clears_the_ground(gait):
    """clear_swing_ankle: only the swinging ankles change, in the first half of the swings
    of the cycles; there both sole ends stay 20 mm up (or no lower than the plan's own) and
    the ankle moves toward the human law (its r against it rises); a bad clearance is
    refused with its value. On the walk's swing blend (the human hip and knee lift the sole
    that the plain retargeting's IK keeps low), the walk's pattern is that blend plus this."""
    from dataclasses import replace

    from robian_control.pattern.retarget import (
        SAGITTAL,
        WALK_OPTIONS,
        WALK_PARAMS,
        clear_swing_ankle,
        params_from_gait,
        sole_heights,
        walk_pattern,
    )

    params = params_from_gait(gait, robian16_geometry(), WALK_PARAMS)
    pattern = retarget(
        gait=gait, params=params, options=replace(WALK_OPTIONS, swing_ankle_clearance=None)
    )
    t, q, g = pattern.t, pattern.q, pattern.geometry
    out = clear_swing_ankle(
        t, q, gait, pattern.stages, pattern.pelvis, pattern.feet, g, 0.020, 0.3, 0.5
    )
    names = list(gait.joint_names)
    c0, c1 = next((a, b) for name, a, b in pattern.stages if name == "cycles")
    cyc = (t >= c0) & (t < c1)
    for i, side in enumerate(("left", "right")):
        ankle = 6 * i + SAGITTAL["ankle_pitch"]
        others = [c for c in range(12) if c % 6 != SAGITTAL["ankle_pitch"]]
        assert np.array_equal(out[:, others], q[:, others])
        stance = pattern.feet[side].contact
        assert np.array_equal(out[stance, ankle], q[stance, ankle])
        legs = slice(6 * i, 6 * i + 6)
        before = sole_heights(g, side, pattern.pelvis, q[:, legs])
        after = sole_heights(g, side, pattern.pelvis, out[:, legs])
        moved = np.abs(out[:, ankle] - q[:, ankle]) > 1e-9
        assert moved.sum() > 20  # the blend did something
        floor = np.minimum(before, 0.020)
        # the share is eroded and averaged between grid points: within 1 mm of the floor
        assert np.all(after[moved] >= floor[moved] - 1e-3)
        human = np.array(
            [gait.evaluate(float(x))[0][names.index(f"{side}_ankle_pitch")] for x in t]
        )
        r0 = np.corrcoef(q[cyc, ankle], human[cyc])[0, 1]
        r1 = np.corrcoef(out[cyc, ankle], human[cyc])[0, 1]
        assert r1 > r0 + 0.1, (side, r0, r1)
        assert np.all(
            np.abs(out[moved, ankle] - human[moved])
            <= np.abs(q[moved, ankle] - human[moved]) + 1e-12
        )
    # the walk's pattern: the same, but for the start posture's blend (before the cycles)
    walk = walk_pattern(gait)
    late = t >= c0 - 0.3
    assert np.array_equal(walk.q[late], out[late])
    with pytest.raises(PatternError, match=r"swing_ankle_clearance must be .* got 0\.5"):
        PlanOptions(swing_ankle_clearance=0.5)
