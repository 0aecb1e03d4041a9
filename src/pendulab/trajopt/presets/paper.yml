# The paper's iLQR swing-up problems (SPEC.md 4.2; weights found with CMA-ES by the
# paper's authors). Cost scaling: stage-cost sum divided by N - 1, final cost not.
problem:
  N: 6000            # steps
  dt: 0.001          # s
  torque_limit: 5.0  # N m, active joint
  variant: 1         # ideal model: Ir = b = cf = 0
  x0: [0.0, 0.0, 0.0, 0.0]
weights:
  acrobot:
    R: 99.7938814
    Q: [20.6969312, 76.9967729, 0.155726136, 5.42226523]
    Qf: [382.623819, 7053.1559, 58.9790058, 90.14595]
  pendubot:
    R: 1.0
    Q: [0.1, 0.2, 0.0, 0.0]
    Qf: [10.0, 20.0, 10.0, 20.0]
