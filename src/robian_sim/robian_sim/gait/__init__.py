"""Human walking reference: marker/force readers, marker sets, IK, normative gait, schedule.

The paper (section II) turns recorded marker positions into the time laws of
the 25 joints by inverse kinematics; DESIGN section 1 item 5 adds the schedule
(positioning, launching, two established cycles, stopping, standing).
"""
