#!/usr/bin/python3
"""Parity relations designed for fault and noise directions (seed 003 section 3.1): the parameters
of a `parity_space` block whose residuals are blind, at every sample and through every transient,
to the faults named by --decouple, and within that the most sensitive to the other faults for
the noise the model describes.

    scripts/parity_design.py MODEL.json --s 3 --decouple 1 [--residuals 1] [--name r]

MODEL.json (discrete time, the block's period):
    {"A": n x n, "B": n x m, "C": p x n, "D": p x m (optional),
     "Bf": n x q, "Df": p x q (optional)       fault directions: fault j enters as Bf_j f, Df_j f
     "Bn": n x w (optional), "Rn": p x p (optional)}   noise: process Bn w, w ~ N(0, I); sensors
                                                        v ~ N(0, Rn) (default I)
Over the window of s + 1 samples, Y_s = O_s x + H_u U_s + H_f F_s + H_n W_s + V_s (H_. the
block-Toeplitz matrices of the Markov parameters). A parity vector v with
    v' O_s = 0 (whatever the state)   and   v' H_f,j = 0 for every decoupled fault j
gives a residual v' (Y_s - H_u U_s) that no decoupled fault moves, whatever its time course
(dynamic decoupling: exact through the transient, not only in steady state). Within that left
null space N the criterion is the ratio of the residual's energy under the other faults to its
noise variance,
    max  v' H_d H_d' v / v' S v,    S = H_n H_n' + I (x) Rn,    v = N w
(the optimal parity vector of Wuennenberg 1990; Ding 2008, chapter 7: a generalised symmetric
eigenvalue problem). The residuals printed are the best `--residuals` eigenvectors, each scaled
to unit noise variance. On stderr: each residual's noise variance beside that of the most
fault-sensitive vector of N that ignores the noise (v' H_d H_d' v / v' v largest), both scaled
to the same fault energy.
Needs numpy and scipy (scripts/install-deps.sh).
"""
import argparse
import json
import sys

import numpy as np
import scipy.linalg as la


def die(msg):
    sys.exit("parity_design.py: " + msg)


def real(v):
    text = "%.12g" % v
    return text if any(c in text for c in ".en") else text + ".0"


def fmt(values):
    return "[" + ", ".join(real(v) for v in np.ravel(values)) + "]"


def toeplitz(A, C, B, D, s):
    """the (s + 1) p x (s + 1) k block-Toeplitz matrix of D and C A^(i-j-1) B"""
    p, k = C.shape[0], B.shape[1]
    H = np.zeros(((s + 1) * p, (s + 1) * k))
    markov = [D] + [C @ np.linalg.matrix_power(A, i) @ B for i in range(s)]
    for i in range(s + 1):
        for j in range(i + 1):
            H[i * p:(i + 1) * p, j * k:(j + 1) * k] = markov[i - j]
    return H


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("model")
    ap.add_argument("--s", type=int, required=True, help="window order: s + 1 samples")
    ap.add_argument("--decouple", default="", help="faults (1-based, comma-separated) the "
                    "residuals must not see")
    ap.add_argument("--residuals", type=int, default=1, help="how many relations to print")
    a = ap.parse_args()
    try:
        with open(a.model) as f:
            m = json.load(f)
    except (OSError, ValueError) as e:
        die("%s: %s" % (a.model, e))
    for key in ("A", "B", "C", "Bf"):
        if key not in m:
            die("%s: no \"%s\"" % (a.model, key))
    A, B, C = (np.atleast_2d(np.array(m[k], float)) for k in ("A", "B", "C"))
    n, mi, p = A.shape[0], B.shape[1], C.shape[0]
    D = np.array(m.get("D", np.zeros((p, mi))), float).reshape(p, mi)
    Bf = np.array(m["Bf"], float).reshape(n, -1)
    q = Bf.shape[1]
    Df = np.array(m.get("Df", np.zeros((p, q))), float).reshape(p, q)
    Bn = np.array(m.get("Bn", np.zeros((n, 1))), float).reshape(n, -1)
    Rn = np.array(m.get("Rn", np.eye(p)), float).reshape(p, p)
    if A.shape != (n, n) or C.shape[1] != n or B.shape[0] != n:
        die("%s: A, B, C do not fit together (A %s, B %s, C %s)" % (a.model, A.shape, B.shape,
                                                                      C.shape))
    dec = [int(x) - 1 for x in a.decouple.split(",") if x.strip()]
    if any(j < 0 or j >= q for j in dec):
        die("--decouple %s: the model has faults 1 to %d" % (a.decouple, q))
    det = [j for j in range(q) if j not in dec]
    if not det:
        die("every fault is decoupled: nothing is left to detect")
    s = a.s
    O = np.vstack([C @ np.linalg.matrix_power(A, i) for i in range(s + 1)])
    Hf = [toeplitz(A, C, Bf[:, [j]], Df[:, [j]], s) for j in range(q)]
    Hn = toeplitz(A, C, Bn, np.zeros((p, Bn.shape[1])), s)
    S = Hn @ Hn.T + np.kron(np.eye(s + 1), Rn)
    # the left null space of [O_s, H_f of the decoupled faults]
    M = np.hstack([O] + [Hf[j] for j in dec])
    U, sv, _ = np.linalg.svd(M)
    rank = int(np.sum(sv > 1e-10 * max(sv[0], 1e-300)))
    N = U[:, rank:]
    if N.shape[1] == 0:
        die("no relation is left over %d samples once the state and faults %s are decoupled: "
            "raise --s" % (s + 1, a.decouple or "none"))
    Hd = np.hstack([Hf[j] for j in det])
    F = N.T @ Hd @ Hd.T @ N
    lam, W = la.eigh(F, N.T @ S @ N)  # ascending
    order = np.argsort(lam)[::-1]
    k = min(a.residuals, int(np.sum(lam > 1e-12 * max(lam.max(), 1e-300))))
    if k < a.residuals:
        die("only %d relation(s) over %d samples see the faults to detect" % (k, s + 1))
    V = []
    for i in order[:k]:
        v = N @ W[:, i]
        V.append(v / np.sqrt(v @ S @ v))  # unit noise variance
    V = np.array(V)
    # the noise-blind choice: the most fault-sensitive direction of N in the plain norm
    lp, Wp = np.linalg.eigh(F)
    vp = N @ Wp[:, -1]
    fe, fe_p = V[0] @ Hd @ Hd.T @ V[0], vp @ Hd @ Hd.T @ vp
    vp = vp * np.sqrt(fe / fe_p)  # the same fault energy as residual 1
    print("residual 1: noise variance 1 (designed) against %.6g for the noise-blind choice at the "
          "same fault energy %.6g" % (vp @ S @ vp, fe), file=sys.stderr)
    print("noise-blind omega = %s" % fmt(vp), file=sys.stderr)
    for i, v in enumerate(V):
        print("residual %d: fault energy / noise variance %.6g" % (i + 1, lam[order[i]]),
              file=sys.stderr)
    print("states = %d; inputs = %d; outputs = %d; s = %d; residuals = %d;" % (n, mi, p, s, k))
    print("A = %s;\nB = %s;\nC = %s;\nD = %s;" % (fmt(A), fmt(B), fmt(C), fmt(D)))
    print("omega = %s;" % fmt(V))


if __name__ == "__main__":
    main()
