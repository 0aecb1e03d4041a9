# replan-tvlqr (pendulab.control.replan): the supervisor for the v3 board. Its iLQR cost and
# LQR / TVLQR weights are fast-tvlqr's (presets/fast_tvlqr.yml); these are its own settings,
# chosen by hand from v3 runs on seeds 0 and 1 (docs/benchmark.md, "replan-tvlqr").
# horizons: the swing-up horizons tried in turn (s), the shortest whose end is within
#   `accept` of the upright (LQR cost-to-go e'Se) is tracked (else the closest end).
# rho, rho_out: the LQR balances once e'Se < rho and until e'Se > rho_out.
# track_max: replan when the TVLQR's cost-to-go to its nominal exceeds it.
acrobot:
  horizons: [0.2, 0.3, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.8]
  accept: 30.0
  rho: 3.0
  rho_out: 10.0
  track_max: 50.0
pendubot:
  horizons: [0.3, 0.5, 0.75, 1.0, 1.5, 2.0, 2.5]
  accept: 10.0
  rho: 3.0
  rho_out: 10.0
  track_max: 50.0
