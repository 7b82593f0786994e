# GARIC's cart-pole rule base (after Berenji & Khedkar 1992: 13 rules on the pole angle and rate,
# the cart position and velocity). Units are ours (SI): rad, rad/s, m, m/s, N. Labels are
# [centre, left spread, right spread]; a null spread is an open side (a shoulder).
# The paper's label values are not reproduced; these were chosen so that the initial controller
# is roughly F = 25 theta + 2.5 theta_dot near the upright, plus cart terms that act while the
# pole is nearly still (VS1 and VS2): up to +/-2 N on the position (rules 10-11) and on the
# velocity (rules 12-13). Session 6 (bench/RESULTS.md): the position rules used to need a cart
# velocity of ~0.3 m/s as well, so a cart at rest off-centre got no restoring force, and under
# the SAM's exploration a bias of 0.05 N on the force ran the cart off the track; as it is now,
# the base tolerates 1 N of bias for 100,000 steps. Antecedents learn at 0.001 of eta (with 0.01
# the weak base is rescued in 2 of 10 seeds, with 0.001 in 10 of 10; bench/RESULTS.md, session 6).
rates: {beta: 0.3, beta_h: 0.3, eta: 0.03, eta_antecedent_factor: 0.001, gamma: 0.9,
        softmin_k: 10.0, hidden: 5,
        sigma_scale: 1.0, critic_output_init: 0.0}
# `weak`, the weakened base of issue 5's check, shifts the ZE consequent's centre by this [N]:
# the pole stays up, the cart drifts off the track (within ~900 steps without learning).
weak_ze_shift_n: 2.0
# `scaled` multiplies every consequent centre and spread by this (a controller too weak to
# balance; learning does not rescue it, bench/RESULTS.md).
scaled_factor: 0.1
inputs:
  - name: theta
    labels: {PO1: [0.2, 0.2, null], ZE1: [0.0, 0.2, 0.2], NE1: [-0.2, null, 0.2],
             VS1: [0.0, 0.1, 0.1]}
  - name: theta_dot
    labels: {PO2: [0.8, 0.8, null], ZE2: [0.0, 0.8, 0.8], NE2: [-0.8, null, 0.8],
             VS2: [0.0, 0.5, 0.5]}
  - name: x
    labels: {PO3: [1.0, 1.0, null], NE3: [-1.0, null, 1.0]}
  - name: x_dot
    labels: {PO4: [1.0, 1.0, null], NE4: [-1.0, null, 1.0]}
outputs: {PL: [10.0, 2.0, 2.0], PM: [5.0, 2.0, 2.0], PS: [2.0, 1.0, 1.0], PVS: [2.0, 1.0, 1.0],
          ZE: [0.0, 0.5, 0.5], NVS: [-2.0, 1.0, 1.0], NS: [-2.0, 1.0, 1.0],
          NM: [-5.0, 2.0, 2.0], NL: [-10.0, 2.0, 2.0]}
rules:
  - {if: {theta: PO1, theta_dot: PO2}, then: PL}
  - {if: {theta: PO1, theta_dot: ZE2}, then: PM}
  - {if: {theta: PO1, theta_dot: NE2}, then: ZE}
  - {if: {theta: ZE1, theta_dot: PO2}, then: PS}
  - {if: {theta: ZE1, theta_dot: ZE2}, then: ZE}
  - {if: {theta: ZE1, theta_dot: NE2}, then: NS}
  - {if: {theta: NE1, theta_dot: PO2}, then: ZE}
  - {if: {theta: NE1, theta_dot: ZE2}, then: NM}
  - {if: {theta: NE1, theta_dot: NE2}, then: NL}
  - {if: {theta: VS1, theta_dot: VS2, x: PO3}, then: PVS}
  - {if: {theta: VS1, theta_dot: VS2, x: NE3}, then: NVS}
  - {if: {theta: VS1, theta_dot: VS2, x_dot: PO4}, then: PS}
  - {if: {theta: VS1, theta_dot: VS2, x_dot: NE4}, then: NS}
