# GARIC's rule base for the biped's ZMP compensator (P2). The same initial rule base serves the
# moment about x and the moment about y; each axis then learns its own copy.
# Inputs: dM, the deviation of the ground moment about the nominal ZMP [N m], and its rate
# [N m/s]. Output: the recommended change of the ground moment [N m], opposing dM, before it is
# spread over the stance ankle, hip and waist joints of that axis.
# Labels are [centre, left spread, right spread]; a null spread is an open side (a shoulder).
# The seed paper gives no label values; these are ours: about 0.1 N m of correction per N m of
# deviation near zero, saturating at 4 N m (a 5 cm ZMP error under 700 N is 35 N m). Twice
# these consequents make the 10-step walk on the 3/2 deg slope fall after 4.1 s, ten times
# them within 0.4 s (bench/RESULTS.md).
rates: {beta: 0.1, beta_h: 0.1, eta: 0.02, eta_antecedent_factor: 0.01, gamma: 0.9,
        softmin_k: 10.0, hidden: 5, sigma_scale: 0.3, critic_output_init: 0.0}
inputs:
  - name: dm
    labels: {PO: [30.0, 30.0, null], ZE: [0.0, 30.0, 30.0], NE: [-30.0, null, 30.0]}
  - name: dm_rate
    labels: {PO: [600.0, 600.0, null], ZE: [0.0, 600.0, 600.0], NE: [-600.0, null, 600.0]}
outputs: {PL: [4.0, 1.0, 1.0], PM: [2.0, 0.8, 0.8], PS: [0.8, 0.4, 0.4],
          ZE: [0.0, 0.2, 0.2],
          NS: [-0.8, 0.4, 0.4], NM: [-2.0, 0.8, 0.8], NL: [-4.0, 1.0, 1.0]}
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
