"""The residual-noise model shared by scripts/detectability.py and scripts/diesel-glr.py: a
Gaussian vector autoregression fitted by least squares, with exogenous regressors when given,

    z(k) = sum_{j=1..p} A_j z(k - j) + B phi(k) + c + e(k),   e ~ N(0, S),

the normal equations summed over the runs (no lag reaches across two runs)."""
import numpy as np


def _regressors(z, p, phi):
    n = len(z) - p
    cols = [z[p - j - 1:p - j - 1 + n] for j in range(p)]
    if phi is not None:
        cols.append(phi[p:])
    return np.hstack(cols + [np.ones((n, 1))])


def fit(runs, p, exog=None):
    """runs: arrays (samples x channels); exog: the regressors of each run (samples x F) or
    None. Returns A (a list of p matrices), c, S and B (None without exog)."""
    q = runs[0].shape[1]
    exog = exog if exog is not None else [None] * len(runs)
    nx = q * p + (exog[0].shape[1] if exog[0] is not None else 0) + 1
    xtx, xty = np.zeros((nx, nx)), np.zeros((nx, q))
    for z, phi in zip(runs, exog):
        x = _regressors(z, p, phi)
        xtx += x.T @ x
        xty += x.T @ z[p:]
    coef = np.linalg.solve(xtx, xty)
    resid, count = np.zeros((q, q)), 0
    for z, phi in zip(runs, exog):
        e = z[p:] - _regressors(z, p, phi) @ coef
        resid += e.T @ e
        count += len(e)
    B = coef[q * p:-1].T if exog[0] is not None else None
    return [coef[j * q:(j + 1) * q].T for j in range(p)], coef[-1], resid / count, B
