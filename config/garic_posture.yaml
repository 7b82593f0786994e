# GARIC's rule base for the posture compensation (garic_compensator `compensation: posture`).
# The same initial rule base serves the moment about x and the moment about y; each axis then
# learns its own copy.
# Inputs: dM, the deviation of the ground moment about the nominal ZMP [N m], and its rate
# [N m/s]. Output: the ground-moment change the posture should make [N m], opposing dM; the
# damping law (biped_control/garic/posture.py) turns it into a pelvis shift.
# Labels are [centre, left spread, right spread]; a null spread is an open side (a shoulder).
# A plain 3 x 3 table over one universe per variable, the outputs evenly spaced over the
# input's universe (a 5 cm ZMP error under the robot's weight is about 35 N m): nothing here
# is fitted to a slope or a walk, so that learning has the labels to tune.
rates: {beta: 0.1, beta_h: 0.1, eta: 0.02, eta_antecedent_factor: 0.01, gamma: 0.9,
        softmin_k: 10.0, hidden: 5, sigma_scale: 3.0, critic_output_init: 0.0}
inputs:
  - name: dm
    labels: {PO: [30.0, 30.0, null], ZE: [0.0, 30.0, 30.0], NE: [-30.0, null, 30.0]}
  - name: dm_rate
    labels: {PO: [600.0, 600.0, null], ZE: [0.0, 600.0, 600.0], NE: [-600.0, null, 600.0]}
outputs: {PL: [30.0, 10.0, 10.0], PM: [20.0, 10.0, 10.0], PS: [10.0, 10.0, 10.0],
          ZE: [0.0, 10.0, 10.0],
          NS: [-10.0, 10.0, 10.0], NM: [-20.0, 10.0, 10.0], NL: [-30.0, 10.0, 10.0]}
rules:
  - {if: {dm: PO, dm_rate: PO}, then: NL}
  - {if: {dm: PO, dm_rate: ZE}, then: NM}
  - {if: {dm: PO, dm_rate: NE}, then: NS}
  - {if: {dm: ZE, dm_rate: PO}, then: NS}
  - {if: {dm: ZE, dm_rate: ZE}, then: ZE}
  - {if: {dm: ZE, dm_rate: NE}, then: PS}
  - {if: {dm: NE, dm_rate: PO}, then: PS}
  - {if: {dm: NE, dm_rate: ZE}, then: PM}
  - {if: {dm: NE, dm_rate: NE}, then: PL}
