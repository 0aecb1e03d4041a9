# Free iLQR-MPC (fixed goal x* = [pi, 0, 0, 0], no nominal trajectory): the paper's settings
# (SPEC.md 4.3), for pendulab.control.ilqr_mpc. Same conventions as ilqr_mpc.yml;
# energy_final weighs (E - E*)^2 at the end of the horizon (J^-2).
# initial_guess: computed online at start-up, as the reference implementation does
# (compute_init_traj): iLQR on the same cost over N steps (5 s) from x0, at most max_iter
# iterations; it is the first warm start and feeds the inputs entering the horizon.
# ls_steps: 6 line-search trials, as the stabilising presets (on a 45-run sample of the paper
# benchmark the successes were those of 12 trials, in 12% less time on the pendubot).
acrobot:
  N: 200
  dt: 0.005
  max_iter: 2
  mu_init: 1.0
  mu_min: 1.0e-4
  mu_max: 1.0e+4
  atol: 1.0e-6
  ls_steps: 6
  x0: [0.0, 0.0, 0.0, 0.0]
  initial_guess: {N: 1000, max_iter: 100}
  R: 1.0e-4
  Q: [0.1, 0.1, 0.01, 0.5]
  Qf: [10.0, 10.0, 1.0, 1.0]
  energy_final: 1.0
pendubot:
  N: 200
  dt: 0.005
  max_iter: 2
  mu_init: 1.0
  mu_min: 1.0e-4
  mu_max: 1.0e+4
  atol: 1.0e-6
  ls_steps: 6
  x0: [0.0, 0.0, 0.0, 0.0]
  initial_guess: {N: 1000, max_iter: 100}
  R: 1.0e-4
  Q: [0.0, 0.0, 0.0, 0.0]
  Qf: [10.0, 10.0, 0.5, 0.5]
