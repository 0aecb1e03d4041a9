# library-rti (pendulab.control.rti): library-tvlqr's plans (presets/library_tvlqr.yml, its
# supervisor and library) tracked by a real-time-iteration iLQR-MPC; chosen by hand from v3
# runs (docs/benchmark.md, "library-rti", issue 20). Keys of library_tvlqr.yml given here
# override it for this entry.
# N: the MPC's horizon (steps of 2 ms).
# max_iter: iLQR iterations per control call at most (the compute bound).
# ls_steps: line-search trials per iteration (alpha = 1, 1/2, ...).
# mu_init: the regularisation at each join (carried from call to call after it).
acrobot:
  N: 100
  max_iter: 1
  ls_steps: 4
  mu_init: 0.1
pendubot:
  N: 100
  max_iter: 1
  ls_steps: 4
  mu_init: 0.1
