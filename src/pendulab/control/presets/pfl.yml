# PFL with energy shaping + LQR handover (SPEC.md 4.4), for pendulab.control.pfl.
# Per robot: the LQR weights (Q diagonal, R on the active input) used for the handover
# when V(x) = e^T S e < cut; per "model/method": the PFL gains (kp, kd, ke) and the cut.
# "source: paper" marks the published values (Wiebe et al., IEEE RAM 2024); they were
# tuned by the authors on the ideal models (Ir = b = cf = 0), dt = 0.002, 20 s, start
# [0.1, 0, 0, 0], torque limit 5 N m.
# "source: tuned" (keys ".../tuned") marks gains found with pendulab's CMA-ES in the same
# setting, on the loss averaged over the nominal run and 2 runs with random torque pulses:
#   pendulab tune --controller pfl --robot ROBOT --params MODEL --budget 600 --workers 2
#       --seed 0 --perturbations 2
# They swing up faster and from more starts; they were tuned while the simulator dropped the
# pulses on the passive joint, and with those pulses survive few perturbation profiles
# (docs/control.md, benchmarks/pfl_presets.py).
# "source: identified" (keys ".../identified") marks gains for a design model with the
# motors' rotor inertia (Ir > 0: the identified models and their friction-free variants, on
# which a compensated run designs), used instead of the paper's where the model has such an
# entry. Acrobot M1: the paper's gains (kp ~ 0.01: the elbow is barely held) swing the
# friction-free M1 (Ir kept) up from none of the 6 nearby starts of benchmarks/pfl_presets.py,
# compensated or not; Spong's choice of a stiff elbow loop (kp, kd large) with energy pumping
# does from all 12 starts there; these are the grid point with the earliest worst swing-up:
#   python benchmarks/pfl_presets.py --identified-grid
acrobot:
  Q: [0.97, 0.93, 0.39, 0.26]
  R: 0.11
  models:
    M1/collocated: {kp: 0.0093613, kd: 0.99787652, ke: 0.9778557, cut: 5.0, source: paper}
    M1/collocated/tuned: {kp: 0.00020696153163321797, kd: 5.809959501817338, ke: 8.17255190997772, cut: 2.6979947768903894, source: tuned}
    M1/collocated/identified: {kp: 20.0, kd: 6.0, ke: 8.0, cut: 5.0, source: identified}
    M2/collocated: {kp: 1.0, kd: 1.0, ke: 1.0, cut: 15.0, source: paper}
    M2/collocated/tuned: {kp: 0.05627145613703652, kd: 1.3074879267176915, ke: 8.857808929191823, cut: 32.87313570380944, source: tuned}
pendubot:
  Q: [0.00125, 0.65, 0.000688, 0.000936]
  R: 25.0
  models:
    M1/collocated: {kp: 8.0722899, kd: 4.92133648, ke: 3.53211381, cut: 50.0, source: paper}
    M1/collocated/tuned: {kp: 46.94834618598957, kd: 1.7544349630529052, ke: 0.11645641049344906, cut: 49.92918795951255, source: tuned}
    M2/collocated: {kp: 8.0722899, kd: 4.92133648, ke: 3.53211381, cut: 15.0, source: paper}
    M2/collocated/tuned: {kp: 41.4665093869204, kd: 3.4014024396354, ke: 1.9463162752074512, cut: 79.23475142885435, source: tuned}
