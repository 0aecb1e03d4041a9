# robust-tvlqr (pendulab.control.fast_swingup): fast-tvlqr's swing-up (the same iLQR nominal:
# horizon, Q, R, Qf of presets/fast_tvlqr.yml), its balancing LQR, TVLQR and a Kalman estimate
# near the upright tuned by CMA-ES on the community's robustness v2 score (pendulab tune
# --controller fast-tvlqr --objective robustness-v2 --keep-nominal; docs/control.md), with the
# sim-v2 score kept above --floor.
# Each robot's entry is the tuned.yml of the command in its source (from fast-tvlqr's entry
# with the rig's estimator, pendulab.tune.leaderboard.tune_start).
# horizon, Q, R, Qf, blend: as in fast_tvlqr.yml. lqr_Q, lqr_R: the balancing LQR at the
#   upright; tvlqr_Q, tvlqr_R: the TVLQR's (its final cost is the LQR's S).
# estimator: the velocity measurement variance ((rad/s)^2) of the Kalman filter on the design
#   model at the upright that feeds both from the first reading within (0.2, 0.2, 2, 2) of
#   the upright on (pendulab.control.estimation.UprightEstimator, the rig's process noise).
# predictor: the largest measurement delay (s) identified online from the readings and
#   predicted over (pendulab.control.predictor.DelayPredictor; absent: none); 0.04 s is the
#   robustness board's largest delay, set by hand after the tuning (the weights are the
#   tuned ones, found without it).
acrobot:
  horizon: 1.6029055049263448
  Q: [0.16888107655778628, 0.16888107655778628, 0.03841882457122109, 0.03841882457122109]
  R: 1.035133829373951
  Qf: [348.41594975227525, 348.41594975227525, 1576.3434214421504, 1576.3434214421504]
  lqr_Q: [0.97, 0.93, 0.07022937613970244, 0.04681958409313496]
  lqr_R: 0.010280597922428154
  tvlqr_Q: [1.0, 1.0, 0.1, 0.1]
  tvlqr_R: 0.46689069206797135
  blend: 0.2
  estimator: 0.045877283685114706
  predictor: 0.04
  source: pendulab tune --controller fast-tvlqr --objective robustness-v2 --robot acrobot --budget
    80 --sigma0 0.5 --floor 0.66 --keep-nominal --seed 0
pendubot:
  horizon: 2.5305472010617405
  Q: [0.4743700700145883, 0.4743700700145883, 0.24146282091392934, 0.24146282091392934]
  R: 5.906353029171659
  Qf: [262.48291278504234, 262.48291278504234, 1059.6796202350217, 1059.6796202350217]
  lqr_Q: [0.97, 0.93, 0.6491120086642412, 0.43274133910949414]
  lqr_R: 0.010682372378169899
  tvlqr_Q: [1.0, 1.0, 0.1, 0.1]
  tvlqr_R: 0.11181178714953655
  blend: 0.2
  estimator: 0.0009280788933599184
  predictor: 0.04
  source: pendulab tune --controller fast-tvlqr --objective robustness-v2 --robot pendubot --budget
    80 --sigma0 0.5 --floor 0.69 --keep-nominal --seed 0
