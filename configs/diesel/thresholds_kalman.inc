# written by scripts/diesel-thresholds.py for configs/diesel/diesel_kalman.cfg: 40 fault-free drive cycles (seeds 1001..1040),
# 820040 samples per residual. Eq. 18: rbar = [0.005557, -0.0009692, 0.005318], sigma = [0.06565, 0.06715, 0.06758];
# largest sustained fault-free excursion per residual [0.212, 0.2314, 0.2355]; Gumbel bounds for 0.002 false
# alarms per cycle = [0.2633, 0.2764, 0.2633], i.e. delta = [4.01, 4.12, 3.9] plain sigmas, written as sigma = bound / 4.60.
mu = [0.00555714, -0.00096921, 0.00531762];
sigma = [0.0572354, 0.0600916, 0.0572354];
