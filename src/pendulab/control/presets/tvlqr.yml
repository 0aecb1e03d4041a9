# TVLQR weights of the paper (SPEC.md 4.3; Wiebe et al., IEEE RAM 2024), for
# pendulab.control.tvlqr. Continuous-time cost x_N^T Qf x_N + int (x^T Q x + u^T R u) dt
# (the discrete recursion scales Q and R by dt); Q, Qf are diagonals, R acts on the
# active input only.
acrobot:
  Q: [1.0, 1.0, 1.0, 1.0]
  R: 1.0
  Qf: [1.0, 1.0, 1.0, 1.0]
pendubot:
  Q: [0.64, 0.56, 0.13, 0.037]
  R: 0.82
  Qf: [0.64, 0.56, 0.13, 0.037]
