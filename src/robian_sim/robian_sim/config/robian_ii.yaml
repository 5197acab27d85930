# Robian II parameters (SI units). Read by robian_sim (models) and robian_gse
# (the GSE), so that the simulated mechanism and the GSE can never disagree.
body:
  mass: 25.0      # [kg] Robian II (paper, abstract)
  height: 1.10    # [m]

# The RPPP torso (paper section III.C, Fig. 4, Table I). m1 + m2 is not taken
# from Table I (9.77 kg): it is the remainder that makes the RPPP's total mass
# equal to the realistic upper part's mass of the same scaled manikin
# (de Leva 1996 fractions; docs/architecture.md, 'RPPP and GSE'), because the GSE's vertical
# equation turns any mass mismatch into a drift of the vertical slider.
rppp:
  a: 0.25         # [m] height of the horizontal sliders above the embedding point (Table I)
  m3: 3.1         # [kg] forward moving mass, slider q2 (Table I)
  m4: 1.82        # [kg] vertical moving mass, slider q3 (Table I)
  m5: 2.76        # [kg] lateral moving mass, slider q4 (Table I)
  Iy: 0.295       # [kg m^2] inertia of the 5 links about the vertical axis at q = 0 (Table I)
  # [m] +/- stroke of the forward slider. A design parameter (the paper gives none; it
  # sizes the strokes from its Fig. 8). The GSE's Fx equation makes m3 q2 follow M x_com of
  # the upper part (M = 12.28 kg at 25 kg): the normative gait's trunk lean (0.115 rad)
  # moves x_com 23 mm forward, so q2 rises to 0.091 m in positioning and the gait's swing
  # takes it to 0.109 m (`robian analyze equivalence`, Fig. 8). 0.12 m keeps 10 % margin;
  # 0.10 m clamps q2 and breaks the equivalence (see robian_gse.gse, Drift).
  stroke_x: 0.12
  stroke_z: 0.05  # [m] +/- stroke of the vertical slider
  stroke_y: 0.10  # [m] +/- stroke of the lateral slider

# Servo gains of the RPPP joints (read by robian_sim.rppp_model.rppp_actuators; the
# values and their reasons are rppp_model.DEFAULT_ACTUATORS'). Yaw in N m/rad,
# N m s/rad, N m; sliders in N/m, N s/m, N.
rppp_actuators:
  kp_yaw: 300.0
  kv_yaw: 15.0
  force_yaw: 30.0
  kp_slide: 5000.0
  kv_slide: 150.0
  force_slide: 300.0

# Distributed foot/ground contact (paper section II, ref. [8]): 4 x 3 spheres per
# sole (heel, midfoot, forefoot rows on the foot, one row on the toes), each a
# linear spring-damper in the normal direction. The mapping of stiffness and damping
# to MuJoCo's mass-normalised solref/solimp is robian_sim.models.contact.contact_solref.
# stiffness and damping (robot_foot.contact_damping too) are those of a 25 kg body; another
# body's points take them x mass / 25 kg, the same contact time constant, sinkage and damping
# ratio at every body (robian_sim.models.contact.body_scale).
contact:
  stiffness: 50000.0  # [N/m] per contact point (25 kg on 24 points: 0.20 mm static sinkage)
  damping: 600.0      # [N s/m] per contact point (robian16's sole: robot_foot below)
  friction: 0.9       # sliding friction coefficient (<= 1; rubber sole on a hard floor)
  impedance: 0.5      # MuJoCo solimp d (constant); 0.9 made the feet bounce (contact_solref)
  impratio: 10.0      # MuJoCo frictional-to-normal impedance ratio (less tangential creep)
  sphere_radius: 0.008  # [m] contact sphere radius (the feasibility prototype's)

# Flexible feet: a passive sprung toe joint at the metatarsal heads.
feet:
  toe_stiffness: 40.0  # [N m/rad] (forefoot bending spring, design choice)
  toe_damping: 0.5     # [N m s/rad]

# robian16's feet (not human25's, which keep the anthropometric foot above). Robian II is
# a robot: a sole plate as wide as the feasibility prototype's foot that walked (0.16 x 0.08 m;
# de Leva's foot length, 0.16 m at 1.10 m, is kept) instead of the human's 0.055 H
# (0.0605 m), which widens the lateral ZMP margin from +/-20 to +/-30 mm; rigid (no
# loaded toe: the heel-rise + toe-spring launch tipped the robot in experiments).
robot_foot:
  width_ratio: 0.5  # sole width / foot length [-] (0.08 / 0.16, the prototype's)
  rigid: 1          # 1: all 4 x 3 contact points on the foot plate; 0: sprung toe row
  # [N s/m] per contact point of the sole plate (replaces contact.damping for robian16).
  # 600 left a heel strike on the heel row's 3 points at a damping ratio of about 0.5 for
  # the robot's mass: the landing foot bounced off and the load chattered between the feet
  # (ZMP margin share 0.84 instead of 0.93, measured); 1500 is ~1.2 on 3 points (a rubber
  # pad under a plate). Not for human25: its light sprung toe (mass-normalised damping rate
  # x timestep = 7 at 1500) made the contact force alternate +/-7 % step by step.
  contact_damping: 1500.0

# Joint PD gains tau = Kp (q_d - q) + Kv (qd_d - qd), realised by MuJoCo position
# actuators. Values hold for the 25 kg / 1.10 m body (params.REFERENCE_MASS_KG and
# REFERENCE_HEIGHT_M, the shipped body above); a model of another mass m and height h scales
# them by (m h) / (25 kg x 1.10 m), as gravity torques scale, whatever the body section says.
# Legs: as the feasibility prototype, docs/experiments/feasibility_prototype.md (kp 1000 worked, kp
# 400 sagged and fell). Trunk: the same, it carries half the body. Neck and arms carry < 1 kg
# segments at 25 kg: softer servos, damping ratio about 1 for their inertia.
joint_control:
  leg_kp: 1000.0    # [N m/rad]
  leg_kv: 20.0      # [N m s/rad]
  trunk_kp: 1000.0
  trunk_kv: 20.0
  neck_kp: 100.0
  neck_kv: 2.0
  arm_kp: 100.0
  arm_kv: 2.0

# Torque limits of the rotary joint servos, [N m] per kg of body mass (at most 2 N m/kg,
# i.e. 50 N m at 25 kg, the project's cap). Both sides share a value.
actuators:
  hip_yaw: 1.0
  hip_roll: 2.0
  hip_pitch: 2.0
  knee_pitch: 2.0
  ankle_pitch: 2.0
  ankle_roll: 1.5
  lumbar_pitch: 2.0
  lumbar_roll: 2.0
  lumbar_yaw: 1.0
  thorax_pitch: 2.0
  neck_pitch: 0.4
  neck_roll: 0.4
  neck_yaw: 0.2
  shoulder_pitch: 0.6
  shoulder_roll: 0.6
  elbow_pitch: 0.4
