# PFL with energy shaping + LQR handover (SPEC.md 4.4), for pendulab.control.pfl.
# Per robot: the LQR weights (Q diagonal, R on the active input) used for the handover
# when V(x) = e^T S e < cut; per "model/method": the PFL gains (kp, kd, ke) and the cut.
# "source: paper" marks the published values (Wiebe et al., IEEE RAM 2024); they were
# tuned by the authors on the ideal models (Ir = b = cf = 0), dt = 0.002, 20 s, start
# [0.1, 0, 0, 0], torque limit 5 N m.
acrobot:
  Q: [0.97, 0.93, 0.39, 0.26]
  R: 0.11
  models:
    M1/collocated: {kp: 0.0093613, kd: 0.99787652, ke: 0.9778557, cut: 5.0, source: paper}
    M2/collocated: {kp: 1.0, kd: 1.0, ke: 1.0, cut: 15.0, source: paper}
pendubot:
  Q: [0.00125, 0.65, 0.000688, 0.000936]
  R: 25.0
  models:
    M1/collocated: {kp: 8.0722899, kd: 4.92133648, ke: 3.53211381, cut: 50.0, source: paper}
    M2/collocated: {kp: 8.0722899, kd: 4.92133648, ke: 3.53211381, cut: 15.0, source: paper}
