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
# The simulation entries (leaderboard/<robot>/simulation_v2/con_ilqr_tvlqr*.py) set no
# filter: the board's runs see the true state.
# rig: the options of their real-rig scripts (experiments/design_C.1/tvlqr_<robot>.py),
#   the record's rig settings (pendulab rig run only):
#   velocity_filter, velocity_cut: the low-pass y <- (1 - a) y + a cut(x) per control step,
#     velocities below velocity_cut (rad/s) read as 0 (their real acrobot run's vel_filt
#     columns are exactly 0.8 vel_filt_prev + 0.2 cut(vel_meas, 0.1), positions unfiltered);
#   handover_rho: hand over once the cost-to-go of the robot's LQR is below rho (their
#     rho files of controller_parameters/design_C.1/model_1.1/<robot>/lqr);
#   design_limits: the torque limits TVLQR and LQR are designed with, a nonzero limit
#     actuating the joint (their plant infers the actuation from a zero limit): the
#     acrobot script's [0.5, 5.0] drives the shoulder motor too, within 0.5 N m;
#   Q, Qf, R, lqr_R: their real scripts' weights (Qf per step as above; the pendubot's
#     LQR R is their 8 x R_lqr, R_lqr taken as the entry's 0.11);
#   estimator: the rig's estimate instead (kalman: pendulab.control.UprightEstimator); the
#     pendubot's, because behind their low-pass its passive elbow creeps out of the box
#     on the virtual rig (docs/hardware.md).
acrobot:
  trajectory: design_C.1_model_1.1_acrobot
  Q: [0.64, 0.56, 0.13, 0.037]
  R: 0.82
  Qf: {times_Q: 100.0}
  handover_eps: [0.1, 0.1, 0.5, 0.5]
  fit_pieces: 40
  lqr: {Q: [0.97, 0.93, 0.39, 0.26], R: 0.11}
  rig:
    Q: [0.64, 0.56, 0.13, 0.067]
    Qf: [0.64, 0.56, 0.13, 0.067]
    design_limits: [0.5, 5.0]
    handover_rho: 0.1223754883788025
    velocity_filter: [1.0, 1.0, 0.2, 0.2]
    velocity_cut: 0.1
pendubot:
  trajectory: design_C.1_model_1.1_pendubot
  Q: [0.64, 0.56, 0.13, 0.037]
  R: 0.82
  Qf: lqr_cost_to_go
  handover_eps: [0.05, 0.05, 0.1, 0.1]
  fit_pieces: 40
  lqr: {Q: [0.97, 0.93, 0.39, 0.26], R: 0.11}
  rig:
    Q: [1.0, 1.0, 1.0, 1.0]
    R: 2.0
    Qf: lqr_cost_to_go
    lqr_R: 0.88
    design_limits: [5.0, 0.0]
    handover_rho: 0.1284790040036804
    estimator: kalman
