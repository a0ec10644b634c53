# written by scripts/diesel-thresholds.py: 40 fault-free drive cycles (seeds 1001..1040),
# 820040 samples per residual. Eq. 18: rbar = [-0.00868, -0.0651, 0.0005526], sigma = [0.2589, 0.3583, 0.2794];
# largest sustained fault-free excursion per residual [1.379, 2.39, 1.269]; Gumbel bounds for 0.002 false
# alarms per cycle = [1.689, 2.989, 1.689], i.e. delta = [6.52, 8.34, 6.04] plain sigmas, written as sigma = bound / 4.60.
mu = [-0.00867959, -0.0651004, 0.000552575];
sigma = [0.36715, 0.64971, 0.36715];
