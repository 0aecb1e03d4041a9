# The community's iLQR-Riccati leaderboard entry (RealAIGym simulation v2;
# ../shared/LEADERBOARDS.md "Their entries' settings"), for pendulab.control.community.
# trajectory: a folder of control/community/ (their iLQR swing-up with its own K, k).
# Their stabiliser replays it with its own feed-forward and gains, u = u_d + k + K (x - x_d)
# (K in the community's sign convention, pendulab's Trajectory one), then hands over to the
# LQR once, for good, when |wrapped x - x*| < handover_eps.
acrobot:
  trajectory: design_C.1_model_1.1_acrobot
  handover_eps: [0.05, 0.05, 0.1, 0.1]
  lqr: {Q: [0.97, 0.93, 0.39, 0.26], R: 0.11}
pendubot:
  trajectory: design_C.1_model_1.1_pendubot
  handover_eps: [0.05, 0.05, 0.1, 0.1]
  lqr: {Q: [0.97, 0.93, 0.39, 0.26], R: 0.11}
