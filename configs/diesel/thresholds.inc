# written by scripts/diesel-thresholds.py for configs/diesel/diesel_bank.cfg: 40 fault-free drive cycles (seeds 1001..1040),
# 820040 samples per residual. Eq. 18: rbar = [-0.004231, -0.06979, 0.01064], sigma = [0.2757, 0.3493, 0.2488];
# largest sustained fault-free excursion per residual [1.074, 2.448, 1.027]; Gumbel bounds for 0.002 false
# alarms per cycle = [1.403, 3.106, 1.403], i.e. delta = [5.09, 8.89, 5.64] plain sigmas, written as sigma = bound / 4.60.
mu = [-0.00423094, -0.0697909, 0.0106379];
sigma = [0.305054, 0.675139, 0.305054];
