# A robustness protocol in the layout of Protocol.to_yaml (docs/benchmark.md):
#   pendulab benchmark --robot pendubot --controller tvlqr --protocol docs/examples/protocol.yml --out out/b
name: noise-and-kicks
success_rule: final            # "reached" (any time) or "final" (the final state)
eps: [0.35, 0.35, 1.0, 1.0]    # goal region around the upright: q1, q2 (rad), dq1, dq2 (rad/s)
run: {t_final: 10.0, dt: 0.002}  # or null: the paper's timing per controller family
criteria:
  - {name: m2, category: model, kind: model, quantity: m2, relative: true,
     values: [0.8, 0.9, 1.0, 1.1, 1.2]}
  - {name: velocity_noise, category: noise, kind: meas_noise_vel, values: [0.0, 0.1, 0.2],
     repetitions: 5, variants: [none, lowpass, kalman]}
  - {name: delay, category: delay, kind: delay, values: [0.0, 0.01, 0.02]}
  - {name: kicks, category: perturbation, kind: perturbation, repetitions: 10}
perturbation: {n_per_joint: 2, min_dist: 2.0, s_range: [0.05, 0.1], a_range: [0.5, 3.0]}
# every other key takes its default: nominal_variant 1, torque_limit 6.0, integrator rk4,
# noise_majority 0.5, lowpass_alpha, cost_Q, cost_R, cost_Qf, model null
