# fast-tvlqr (pendulab.control.fast_swingup): a short iLQR swing-up at 2 ms with the full
# 6 N m, its cost weights tuned by CMA-ES on the community's simulation v2 score
# (pendulab tune --controller fast-tvlqr --objective sim-v2; docs/benchmark.md), TVLQR along
# it, then the LQR once the nominal has ended.
# Each robot's entry is the tuned.yml of the command in its source (from the hand-scan
# start pendulab.tune.leaderboard.TUNE_START); sim-v2 0.708 (acrobot), 0.699 (pendubot).
# horizon: T (s). Q, R, Qf: the iLQR cost (diagonals; pendulab.trajopt QuadraticCost, the
#   stage sum divided by N - 1). lqr_Q, lqr_R: the balancing LQR at the upright (SPEC.md
#   4.4's acrobot weights). tvlqr_Q, tvlqr_R: the TVLQR's (its final cost is the LQR's S).
# blend: the window (s) after the nominal's end over which the TVLQR's torque is blended
#   into the LQR's.
acrobot:
  horizon: 1.6029055049263448
  Q: [0.16888107655778628, 0.16888107655778628, 0.03841882457122109, 0.03841882457122109]
  R: 1.035133829373951
  Qf: [348.41594975227525, 348.41594975227525, 1576.3434214421504, 1576.3434214421504]
  lqr_Q: [0.97, 0.93, 0.39, 0.26]
  lqr_R: 0.11
  tvlqr_Q: [1.0, 1.0, 0.1, 0.1]
  tvlqr_R: 1.0
  blend: 0.2
  source: pendulab tune --controller fast-tvlqr --objective sim-v2 --robot acrobot
    --budget 300 --sigma0 0.5 --seed 0
pendubot:
  horizon: 2.5305472010617405
  Q: [0.4743700700145883, 0.4743700700145883, 0.24146282091392934, 0.24146282091392934]
  R: 5.906353029171659
  Qf: [262.48291278504234, 262.48291278504234, 1059.6796202350217, 1059.6796202350217]
  lqr_Q: [0.97, 0.93, 0.39, 0.26]
  lqr_R: 0.11
  tvlqr_Q: [1.0, 1.0, 0.1, 0.1]
  tvlqr_R: 1.0
  blend: 0.2
  source: pendulab tune --controller fast-tvlqr --objective sim-v2 --robot pendubot
    --budget 300 --sigma0 0.5 --seed 0
