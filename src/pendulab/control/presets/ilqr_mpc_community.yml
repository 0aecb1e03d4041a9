# The community's iLQR-MPC (stabilising) leaderboard entry (RealAIGym simulation v2;
# ../shared/LEADERBOARDS.md "Their entries' settings"), for pendulab.control.community,
# as their code runs it (leaderboard/<robot>/simulation_v2/con_ilqr_ilqrmpc_lqr.py, their
# ILQRMPCCPPController and C++ ilqr_mpc / ilqr; docs/control.md lists what differs from
# pendulab's MPC).
# trajectory: a folder of control/community/; fitted by polynomials of degree fit_degree
#   over fit_pieces runs of samples and resampled at the MPC's dt (community_resample),
#   the MPC tracks and starts from it; handover to the LQR once, for good, when
#   |wrapped x - x*| < handover_eps.
# mpc: the keys of presets/ilqr_mpc.yml (pendulab.control.ilqr_mpc) with their values.
#   solver community: their iLQR and MPC step (ILQROptions.solver; additive
#   regularisation from mu_init 1.0 at every step, x mu_down 0.7 after a step that lowers
#   the cost, x mu_up 2 otherwise, in [0.01, 1e4]; the full step always; stop when the
#   expected reduction is below atol 1e-6; at most max_iter 10 iterations).
#   N 99 steps: their N = 100 knots, of dt 0.002 s (their control step).
#   Stage weights Q = (sCp1, sCp2, sCv1, sCv2), R = sCu (the active input's), final
#   Qf = (fCp1, fCp2, fCv2, fCv2): their set_cost_parameters passes fCv2 for both velocity
#   weights, so their fCv (10, 1) acts as (1, 1); final_phase: the weights once the
#   window (and one knot beyond) runs past the trajectory's end.
# Their script's N_init 1000 and max_iter_init 1000 are never used: there is no first
# long solve (load_init_traj sets the reference; compute_init_traj is not called).
acrobot:
  trajectory: design_C.1_model_1.1_acrobot
  fit_pieces: 40
  fit_degree: 3
  handover_eps: [0.14, 0.14, 0.5, 0.5]
  lqr: {Q: [0.97, 0.93, 0.39, 0.26], R: 0.11}
  mpc: &mpc
    solver: community
    N: 99
    dt: 0.002
    max_iter: 10
    mu_init: 1.0
    mu_min: 0.01
    mu_max: 1.0e+4
    mu_up: 2.0
    mu_down: 0.7
    atol: 1.0e-6
    R: 0.1
    Q: [0.1, 0.1, 0.01, 0.1]
    Qf: [100.0, 10.0, 1.0, 1.0]
    final_phase:
      R: 0.1
      Q: [0.1, 0.1, 0.01, 0.01]
      Qf: [10.0, 10.0, 1.0, 1.0]
pendubot:
  trajectory: design_C.1_model_1.1_pendubot
  fit_pieces: 40
  fit_degree: 3
  handover_eps: [0.2, 0.2, 1.0, 1.0]
  lqr: {Q: [0.97, 0.93, 0.39, 0.26], R: 0.11}
  mpc: *mpc
