# library-tvlqr (pendulab.control.library): replan-tvlqr's supervisor (presets/replan_tvlqr.yml
# for the horizons, acceptance and regions; fast_tvlqr.yml for the iLQR cost) whose swing-ups
# are planned when it is built, from where the v3 board's reset leaves the balancing
# pendulum. Chosen by hand from v3 runs on seeds 1 to 3 (docs/control.md, issue 20).
# grid: the reset's targets per angle (grid x grid over [-pi, pi)^2; half solved, the other
#   half their mirror images).
# reset_gains (kp, ki, kd), reset_length (s), reset_limit (N m): the v3 reset
#   (../shared/LEADERBOARDS.md "Simulation v3"), simulated from the upright at rest.
# stride: a plan can be joined at every stride-th knot (and its last).
# tvlqr_Q, tvlqr_R: the plans' TVLQR (stiffer than fast-tvlqr's: joins start off the plan).
# track_max: join again when the TVLQR's cost-to-go to its plan exceeds it.
# catch: once a plan has ended, the LQR takes over below this cost-to-go (rho before).
# catch_torque: before a plan's end, the LQR takes over only where its unsaturated torque
#   is within this share of the limit.
# upright_speeds: plans also from the upright moving at (v1, v2) of this grid (rad/s; half
#   solved, the other half mirrored): where a swing-up that missed the catch arrives.
# time_weight: a lookup scores each knot by its distance e' S_k e plus time_weight (1/s)
#   times the time its plan spends not "up" from there on (SPEC.md 9's height rule; plus 1 s
#   for a plan that ends not up); 0: the nearest knot.
acrobot:
  grid: 12
  reset_gains: [10.0, 0.1, 1.0]
  reset_length: 0.2
  reset_limit: 6.0
  stride: 4
  min_left: 0.1
  tvlqr_Q: [10.0, 10.0, 1.0, 1.0]
  tvlqr_R: 1.0
  track_max: 50.0
  catch: 30.0
  catch_torque: 1.0
  upright_speeds: [-8.0, -4.0, 0.0, 4.0, 8.0]
  time_weight: 0.0
pendubot:
  grid: 12
  reset_gains: [10.0, 0.1, 1.0]
  reset_length: 0.2
  reset_limit: 6.0
  stride: 4
  min_left: 0.1
  tvlqr_Q: [10.0, 10.0, 1.0, 1.0]
  tvlqr_R: 1.0
  track_max: 50.0
  catch: 10.0
  catch_torque: 1.0
  upright_speeds: [-8.0, -4.0, 0.0, 4.0, 8.0]
  time_weight: 0.0
