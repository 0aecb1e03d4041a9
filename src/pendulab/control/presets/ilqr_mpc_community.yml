# The community's iLQR-MPC (stabilising) leaderboard entry (RealAIGym simulation v2;
# ../shared/LEADERBOARDS.md "Their entries' settings"), for pendulab.control.community.
# trajectory: a folder of control/community/; the MPC tracks it, fitted (as their initial
#   guess) by polynomials of degree fit_degree over fit_pieces equal pieces, and starts
#   from it; handover to the LQR once, for good, when |wrapped x - x*| < handover_eps.
# mpc: the keys of presets/ilqr_mpc.yml (pendulab.control.ilqr_mpc) with their values:
#   N 100 knots of dt 0.002 s (their control step), at most max_iter 10 iterations per
#   step, regularisation 1.0 in [0.01, 1e4], stop at a cost reduction below 1e-6, the full
#   step only (ls_steps 1, no line search); stage weights Q = (sCp1, sCp2, sCv1, sCv2),
#   R = sCu (the active input's), final Qf = (fCp1, fCp2, fCv1, fCv2); final_phase: the
#   weights where the window runs past the trajectory's end.
# Not reproduced: their first solve (1000 iterations on a 1000-knot horizon).
acrobot:
  trajectory: design_C.1_model_1.1_acrobot
  fit_pieces: 40
  fit_degree: 3
  handover_eps: [0.14, 0.14, 0.5, 0.5]
  lqr: {Q: [0.97, 0.93, 0.39, 0.26], R: 0.11}
  mpc: &mpc
    N: 100
    dt: 0.002
    max_iter: 10
    mu_init: 1.0
    mu_min: 0.01
    mu_max: 1.0e+4
    atol: 1.0e-6
    ls_steps: 1
    R: 0.1
    Q: [0.1, 0.1, 0.01, 0.1]
    Qf: [100.0, 10.0, 10.0, 1.0]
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
