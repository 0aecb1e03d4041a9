# The community's TVLQR leaderboard entry (RealAIGym simulation v2 and real hardware v2;
# ../shared/LEADERBOARDS.md "Their entries' settings"), for pendulab.control.community.
# trajectory: a folder of control/community/ (the community's iLQR swing-up on
#   design_C.1/model_1.1, dt 0.001, 6 s, 5 N m, and the model it was optimised on).
# Q, R, Qf: the TVLQR weights in the community's per-step convention (their Riccati
#   recursion sums x^T Q x + u^T R u over the steps of the trajectory, unscaled by dt);
#   pendulab's TVLQR scales the stage by dt, so the loader passes Qf dt (same gains).
#   Qf is a diagonal, {times_Q: c} (Qf = c Q) or lqr_cost_to_go (the S of the LQR below).
# handover_eps: hand over to the LQR once, for good, when |wrapped x - x*| < eps.
# lqr: the LQR at the upright (continuous-time, R on the active input).
# velocity_filter: the low-pass y <- (1 - a) y + a x per control step, a per component, in
#   front of the controller: the filter of their real acrobot run (its vel_filt columns are
#   exactly 0.8 vel_filt_prev + 0.2 vel_meas, positions unfiltered); false switches it off.
acrobot:
  trajectory: design_C.1_model_1.1_acrobot
  Q: [0.64, 0.56, 0.13, 0.037]
  R: 0.82
  Qf: {times_Q: 100.0}
  handover_eps: [0.1, 0.1, 0.5, 0.5]
  lqr: {Q: [0.97, 0.93, 0.39, 0.26], R: 0.11}
  velocity_filter: [1.0, 1.0, 0.2, 0.2]
pendubot:
  trajectory: design_C.1_model_1.1_pendubot
  Q: [0.64, 0.56, 0.13, 0.037]
  R: 0.82
  Qf: lqr_cost_to_go
  handover_eps: [0.05, 0.05, 0.1, 0.1]
  lqr: {Q: [0.97, 0.93, 0.39, 0.26], R: 0.11}
  velocity_filter: [1.0, 1.0, 0.2, 0.2]
