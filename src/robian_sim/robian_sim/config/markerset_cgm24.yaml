# Marker set of the CGM2.4 lower-limb protocol (pyCGM2; Vicon Plug-in Gait
# markers plus the CGM2.4 thigh/tibia tracking markers THAP/THAD, TIAP/TIAD and
# the forefoot markers FMH/VMH). Used for the c3d.org sample "pyCGM2 lower limb
# CGM24 Walking01.c3d". PiG's TOE marker sits on the 2nd metatarsal head.
# Lower limbs only: the upper-body laws come from the normative gait.
# Offsets: metres for a 1.78 m body (reference_height), scaled with the subject.
name: cgm24
description: pyCGM2 CGM2.4 lower-limb marker set (Vicon C3D)
reference_height: 1.78
pelvis: [LASI, RASI, LPSI, RPSI]
left: [LASI]
right: [RASI]
front: [LASI, RASI]
back: [LPSI, RPSI]
heel: {left: LHEE, right: RHEE}
toe: {left: LTOE, right: RTOE}
static: null
forces: null
lower_limb_only: true
calibrate_from: walking  # no static trial
place_all: true
markers:
  LASI: {landmark: lm_left_asis}
  RASI: {landmark: lm_right_asis}
  LPSI: {landmark: lm_left_psis}
  RPSI: {landmark: lm_right_psis}
  LTHI: {body: left_thigh, offset: [0.0, 0.09, -0.22], calibrate: true}
  RTHI: {body: right_thigh, offset: [0.0, -0.09, -0.22], calibrate: true}
  LTHAP: {body: left_thigh, offset: [0.07, 0.02, -0.12], calibrate: true}
  RTHAP: {body: right_thigh, offset: [0.07, -0.02, -0.12], calibrate: true}
  LTHAD: {body: left_thigh, offset: [0.07, 0.02, -0.30], calibrate: true}
  RTHAD: {body: right_thigh, offset: [0.07, -0.02, -0.30], calibrate: true}
  LKNE: {landmark: lm_left_knee_lat}
  RKNE: {landmark: lm_right_knee_lat}
  LTIB: {body: left_shank, offset: [0.0, 0.06, -0.22], calibrate: true}
  RTIB: {body: right_shank, offset: [0.0, -0.06, -0.22], calibrate: true}
  LTIAP: {body: left_shank, offset: [0.04, 0.0, -0.12], calibrate: true}
  RTIAP: {body: right_shank, offset: [0.04, 0.0, -0.12], calibrate: true}
  LTIAD: {body: left_shank, offset: [0.04, 0.0, -0.32], calibrate: true}
  RTIAD: {body: right_shank, offset: [0.04, 0.0, -0.32], calibrate: true}
  LANK: {landmark: lm_left_ankle_lat}
  RANK: {landmark: lm_right_ankle_lat}
  LHEE: {landmark: lm_left_heel}
  RHEE: {landmark: lm_right_heel}
  LTOE: {landmark: lm_left_mt2}
  RTOE: {landmark: lm_right_mt2}
  LFMH: {landmark: lm_left_mt1}
  RFMH: {landmark: lm_right_mt1}
  LVMH: {landmark: lm_left_mt5}
  RVMH: {landmark: lm_right_mt5}
