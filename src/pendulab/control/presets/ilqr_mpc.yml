# iLQR-MPC stabilising a nominal trajectory: the paper's settings (SPEC.md 4.3), for
# pendulab.control.ilqr_mpc. Horizon N steps of dt s; at most max_iter iLQR iterations per
# control step, stopping when the cost reduction is below atol. Regularisation mu is
# dimensionless (Quu + mu diag(Quu)). Q, Qf are diagonals (rad, rad/s), R weighs the active
# input (N m). final_phase: weights used where the window runs past the nominal end.
# ls_steps: line-search trials alpha = 1, 1/2, ..., 1/32 per iteration (the reference code
# takes the full step only; on a 45-run sample of the paper benchmark, 6 trials gave the
# success count of 12 in 14% less time on the pendubot).
acrobot:
  N: 100
  dt: 0.005
  max_iter: 10
  mu_init: 1.0
  mu_min: 0.01
  mu_max: 1.0e+4
  atol: 1.0e-6
  ls_steps: 6
  R: 0.1
  Q: [0.1, 0.1, 0.01, 0.1]
  Qf: [100.0, 10.0, 10.0, 1.0]
  final_phase:
    R: 0.1
    Q: [0.1, 0.1, 0.01, 0.01]
    Qf: [10.0, 10.0, 1.0, 1.0]
pendubot:
  N: 100
  dt: 0.005
  max_iter: 10
  mu_init: 1.0
  mu_min: 0.01
  mu_max: 1.0e+4
  atol: 1.0e-6
  ls_steps: 6
  R: 0.001
  Q: [0.01, 0.01, 0.01, 0.01]
  Qf: [100.0, 100.0, 1.0, 1.0]
  final_phase:
    R: 0.001
    Q: [0.01, 0.01, 0.01, 0.01]
    Qf: [100.0, 100.0, 1.0, 1.0]
