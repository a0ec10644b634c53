# written by scripts/diesel-thresholds.py for configs/diesel/diesel_kalman.cfg: 40 fault-free drive cycles (seeds 1001..1040),
# 820040 samples per residual. Eq. 18: rbar = [0.005569, -0.0009551, 0.005261], sigma = [0.06566, 0.06716, 0.06834];
# largest sustained fault-free excursion per residual [0.2121, 0.2312, 0.2386]; Gumbel bounds for 0.002 false
# alarms per cycle = [0.2665, 0.2761, 0.2665], i.e. delta = [4.06, 4.11, 3.9] plain sigmas, written as sigma = bound / 4.60.
mu = [0.00556885, -0.000955129, 0.00526149];
sigma = [0.0579443, 0.0600221, 0.0579443];
