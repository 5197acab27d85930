# Marker set of the BMClab lower-body walking trials (BMClab/BMC data/walk1.*,
# CC BY 4.0): 28 markers, pelvis, greater trochanters, lateral and medial knees
# and ankles, fibula heads, tibial tuberosities, heels, MT1/MT2/MT5.
# Lower limbs only: the upper-body laws come from the normative gait.
# Offsets: metres for a 1.78 m body (reference_height), scaled with the subject.
name: bmclab
description: BMClab lower-body walking protocol (Cortex, 150 Hz, .forces plates)
reference_height: 1.78
pelvis: [R.ASIS, L.ASIS, R.PSIS, L.PSIS]
left: [L.ASIS]
right: [R.ASIS]
front: [R.ASIS, L.ASIS]
back: [R.PSIS, L.PSIS]
heel: {left: L.Heel, right: R.Heel}
toe: {left: L.MT2, right: R.MT2}
static: null
forces: walk1.forces
lower_limb_only: true
calibrate_from: walking  # no static trial
place_all: true
markers:
  R.ASIS: {landmark: lm_right_asis}
  L.ASIS: {landmark: lm_left_asis}
  R.PSIS: {landmark: lm_right_psis}
  L.PSIS: {landmark: lm_left_psis}
  # iliac crests: lateral and above the ASIS (no model landmark)
  R.Iliac.Crest: {landmark: lm_right_asis, offset: [-0.06, -0.02, 0.06], calibrate: true}
  L.Iliac.Crest: {landmark: lm_left_asis, offset: [-0.06, 0.02, 0.06], calibrate: true}
  # greater trochanters: lateral of the hip centre (no model landmark)
  R.GTR: {body: right_thigh, offset: [0.0, -0.09, -0.02], calibrate: true}
  L.GTR: {body: left_thigh, offset: [0.0, 0.09, -0.02], calibrate: true}
  R.Knee: {landmark: lm_right_knee_lat}
  L.Knee: {landmark: lm_left_knee_lat}
  R.Knee.Medial: {landmark: lm_right_knee_med}
  L.Knee.Medial: {landmark: lm_left_knee_med}
  # fibula heads (lateral, below the knee) and tibial tuberosities (anterior)
  R.HF: {body: right_shank, offset: [-0.01, -0.05, -0.06], calibrate: true}
  L.HF: {body: left_shank, offset: [-0.01, 0.05, -0.06], calibrate: true}
  R.TT: {body: right_shank, offset: [0.045, 0.0, -0.08], calibrate: true}
  L.TT: {body: left_shank, offset: [0.045, 0.0, -0.08], calibrate: true}
  R.Ankle: {landmark: lm_right_ankle_lat}
  L.Ankle: {landmark: lm_left_ankle_lat}
  R.Ankle.Medial: {landmark: lm_right_ankle_med}
  L.Ankle.Medial: {landmark: lm_left_ankle_med}
  R.Heel: {landmark: lm_right_heel}
  L.Heel: {landmark: lm_left_heel}
  R.MT1: {landmark: lm_right_mt1}
  L.MT1: {landmark: lm_left_mt1}
  R.MT2: {landmark: lm_right_mt2}
  L.MT2: {landmark: lm_left_mt2}
  R.MT5: {landmark: lm_right_mt5}
  L.MT5: {landmark: lm_left_mt5}
