# library-rti (pendulab.control.rti): library-tvlqr's plans (presets/library_tvlqr.yml, its
# supervisor and library) tracked by a real-time-iteration iLQR-MPC; chosen by hand from v3
# runs (docs/benchmark.md, "library-rti", issue 20). Keys of library_tvlqr.yml given here
# override it for this entry.
# N: the MPC's horizon (steps of 2 ms).
# max_iter: iLQR iterations per control call at most (the compute bound).
# ls_steps: line-search trials per iteration (alpha = 1, 1/2, ...).
# mu_init: the regularisation at each join (carried from call to call after it).
# time_weight (1/s), both robots: a lookup scores each knot by its distance plus time_weight
#   times the time its plan spends not "up" from there (library_tvlqr.yml: 0, the nearest
#   knot; issue 20, docs/benchmark.md).
# pendubot, over library_tvlqr.yml: plan_R, the library plans' iLQR input weight (fast-tvlqr's
#   5.9 made slow swing-ups; the plan from the hanging rest keeps fast-tvlqr's), the horizons
#   tried (s, shortest first; replan_tvlqr.yml's and 0.2, 0.4, 0.6) and rho (the LQR's catch).
acrobot:
  N: 100
  max_iter: 1
  ls_steps: 4
  mu_init: 0.1
  time_weight: 20.0
pendubot:
  N: 100
  max_iter: 1
  ls_steps: 4
  mu_init: 0.1
  plan_R: 0.3
  horizons: [0.2, 0.3, 0.4, 0.5, 0.6, 0.75, 1.0, 1.5, 2.0, 2.5]
  rho: 2.0
  time_weight: 2.5
