# Robian II parameters (SI units). Read by robian_sim (models) and robian_gse
# (the GSE), so that the simulated mechanism and the GSE can never disagree.
body:
  mass: 25.0      # [kg] Robian II (paper, abstract)
  height: 1.10    # [m]

# The RPPP torso (paper section III.C, Fig. 4, Table I). m1 + m2 is not taken
# from Table I (9.77 kg): it is the remainder that makes the RPPP's total mass
# equal to the realistic upper part's mass of the same scaled manikin
# (de Leva 1996 fractions; DESIGN section 1 item 7), because the GSE's vertical
# equation turns any mass mismatch into a drift of the vertical slider.
rppp:
  a: 0.25         # [m] height of the horizontal sliders above the embedding point (Table I)
  m3: 3.1         # [kg] forward moving mass, slider q2 (Table I)
  m4: 1.82        # [kg] vertical moving mass, slider q3 (Table I)
  m5: 2.76        # [kg] lateral moving mass, slider q4 (Table I)
  Iy: 0.295       # [kg m^2] inertia of the 5 links about the vertical axis at q = 0 (Table I)
  stroke_x: 0.10  # [m] +/- stroke of the forward slider
  stroke_z: 0.05  # [m] +/- stroke of the vertical slider
  stroke_y: 0.10  # [m] +/- stroke of the lateral slider
