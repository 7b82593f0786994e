# Parameter table of the 70 kg humanoid; `python -m biped_sim.model.urdf_generator` turns it into biped.urdf.
#
# Sources (facts only, values rounded):
#   mass fractions   D. A. Winter, Biomechanics and Motor Control of Human Movement, 4th ed. (2009),
#                    Table 4.1: hand+forearm 0.022, upper arm 0.028, foot 0.0145, leg 0.0465,
#                    thigh 0.100, pelvis 0.142, thorax+abdomen 0.355, head+neck 0.081.
#   lengths          Drillis & Contini segment lengths as fractions of body height H (Winter Fig. 4.1):
#                    thigh 0.245 H, leg 0.246 H, ankle height 0.039 H, upper arm 0.186 H,
#                    forearm 0.146 H, shoulder width 0.259 H; H = 1.75 m.
#   CoM positions    Winter Table 4.1, fraction of segment length from the proximal joint:
#                    thigh 0.433, leg 0.433, upper arm 0.436, forearm+hand 0.682.
# Choices of ours (documented in the README): head and neck are lumped into the trunk; the pelvis CoM
# sits at the pelvis origin (between the hip joints); the trunk CoM is 0.22 m above the waist joint;
# inertias are those of solid cylinders/boxes of the given size; each small link between two
# intersecting joint axes carries `virtual_link_mass_kg`, taken from the neighbouring segment so that
# the total stays 70 kg.
total_mass_kg: 70.0
virtual_link_mass_kg: 0.05
mass_fraction:
  pelvis: 0.142
  trunk: 0.436          # thorax+abdomen 0.355 + head+neck 0.081
  thigh: 0.100
  shank: 0.0465
  foot: 0.0145
  upper_arm: 0.028
  forearm: 0.022
length_m:
  thigh: 0.43
  shank: 0.43
  ankle_height: 0.07     # ankle joint axis above the sole
  hip_half_width: 0.09   # hip joint centre from the pelvis mid-plane
  waist_height: 0.10     # waist joints above the pelvis origin (hip joint height)
  shoulder_height: 0.40  # shoulder joints above the waist joints
  shoulder_half_width: 0.19
  upper_arm: 0.325
  forearm: 0.255
  trunk_com_height: 0.22
sole:
  length_m: 0.22         # along x
  width_m: 0.12          # along y
  thickness_m: 0.03      # collision box height above the sole plane
  ankle_to_sole_centre_x_m: 0.03   # sole centre lies this far ahead of the ankle axis
com_fraction:
  thigh: 0.433
  shank: 0.433
  upper_arm: 0.436
  forearm: 0.682
shape:                   # inertia/collision shapes: cylinder radius or box size [m]
  pelvis_box: [0.20, 0.30, 0.15]
  trunk_box: [0.22, 0.35, 0.60]
  thigh_radius: 0.07
  shank_radius: 0.05
  upper_arm_radius: 0.045
  forearm_radius: 0.04
  foot_box_height: 0.07
# Joint limits: position [rad], velocity [rad/s], effort [N m]. Pitch is positive when the distal
# segment turns backwards about +y (knee flexion is positive, hip flexion negative).
joint_limits:
  hip_yaw:        {lower: -0.6, upper: 0.6, velocity: 8.0, effort: 150.0}
  hip_roll:       {lower: -0.6, upper: 0.6, velocity: 8.0, effort: 300.0}
  hip_pitch:      {lower: -2.0, upper: 0.7, velocity: 8.0, effort: 300.0}
  knee:           {lower: 0.0, upper: 2.4, velocity: 8.0, effort: 300.0}
  ankle_pitch:    {lower: -1.0, upper: 0.8, velocity: 8.0, effort: 250.0}
  ankle_roll:     {lower: -0.5, upper: 0.5, velocity: 8.0, effort: 200.0}
  waist_pitch:    {lower: -0.5, upper: 0.9, velocity: 8.0, effort: 250.0}
  waist_roll:     {lower: -0.5, upper: 0.5, velocity: 8.0, effort: 250.0}
  shoulder_pitch: {lower: -2.5, upper: 2.5, velocity: 8.0, effort: 60.0}
  elbow:          {lower: -2.4, upper: 0.0, velocity: 8.0, effort: 40.0}
