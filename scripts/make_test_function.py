#!/usr/bin/python3
"""Write a sweep file in the contract layout (docs/hdf5.md) for an analytic test
function, so `haulsim stats` can be checked against known Sobol indices.

  /usr/bin/python3 scripts/make_test_function.py ishigami -n 4096 -o ishigami.h5
  build/haulsim stats ishigami.h5

Functions: ishigami (a = 7, b = 0.1, x ~ U(-pi, pi)^3; S1 = 0.314, 0.442, 0;
ST = 0.558, 0.442, 0.244) and gfunction (Sobol g-function, a = 0, 1, 4.5, 9, x ~ U(0,1)^4).
The Saltelli rows (A_j, AB_j^1..AB_j^P, B_j) are built from seeded Monte Carlo A and B.
"""
import argparse
import sys

import h5py
import numpy as np


def ishigami(x):
    return np.sin(x[:, 0]) + 7.0 * np.sin(x[:, 1]) ** 2 + 0.1 * x[:, 2] ** 4 * np.sin(x[:, 0])


def gfunction(x):
    a = np.array([0.0, 1.0, 4.5, 9.0])
    return np.prod((np.abs(4.0 * x - 2.0) + a) / (1.0 + a), axis=1)


FUNCTIONS = {"ishigami": (ishigami, 3, -np.pi, np.pi), "gfunction": (gfunction, 4, 0.0, 1.0)}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("function", choices=sorted(FUNCTIONS))
    ap.add_argument("-n", type=int, default=4096, help="base samples N (rows: N (P + 2))")
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    f, P, lo, hi = FUNCTIONS[args.function]
    rng = np.random.default_rng(args.seed)
    A = lo + (hi - lo) * rng.random((args.n, P))
    B = lo + (hi - lo) * rng.random((args.n, P))
    rows = []
    for j in range(args.n):
        rows.append(A[j])
        for i in range(P):
            ab = A[j].copy()
            ab[i] = B[j, i]
            rows.append(ab)
        rows.append(B[j])
    X = np.array(rows)
    y = f(X)
    with h5py.File(args.output, "w") as h:
        d = h.create_dataset("design/values", data=X)
        d.attrs["units"] = "1"
        d.attrs["names"] = np.array([f"x{i + 1}" for i in range(P)], dtype=h5py.string_dtype())
        d.attrs["units_per_column"] = np.array(["1"] * P, dtype=h5py.string_dtype())
        h["design"].attrs["method"] = "saltelli"
        h["design"].attrs["base_samples"] = args.n
        s = h.create_dataset("runs/status", data=np.ones(len(y), dtype=np.int64))
        s.attrs["units"] = "1"
        r = h.create_dataset(f"results/{args.function}", data=y)
        r.attrs["units"] = "1"
        h["results"].attrs["limits"] = np.array([], dtype=h5py.string_dtype())
    print(f"wrote {args.output}: {args.function}, N = {args.n}, {len(y)} rows")
    return 0


if __name__ == "__main__":
    sys.exit(main())
