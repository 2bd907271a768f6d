#!/usr/bin/env python3
"""Quasi-static rigid-body stability derivatives from `rotorsweep linearize`:
the rotor and inflow states of the averaged model are condensed statically,
A_q = A_bb − A_br A_rr⁻¹ A_rb, and the classic derivatives read off A_q (SI,
mass-normalised; compare the published derivatives in docs/data-provenance.md §8).

    rotorsweep linearize --config bo105 --speed-kt 0 --out lin.parquet
    python scripts/quasi_static_derivatives.py lin.parquet
"""
import sys

import numpy as np
import polars as pl

NAMES = "u v w p q r phi theta psi".split()
PAIRS = [("Xu", "u", "u"), ("Zw", "w", "w"), ("Mq", "q", "q"), ("Mu", "q", "u"), ("Yv", "v", "v"),
         ("Lp", "p", "p"), ("Lv", "p", "v"), ("Nr", "r", "r"), ("Nv", "r", "v")]


def main(path: str) -> int:
    d = pl.read_parquet(path).filter(pl.col("matrix") == "A")
    n = d["row"].max() + 1
    a = np.zeros((n, n))
    for r, c, v in d.select("row", "col", "value").iter_rows():
        a[r, c] = v
    b, r = list(range(9)), list(range(9, n))
    aq = a[np.ix_(b, b)] - a[np.ix_(b, r)] @ np.linalg.solve(a[np.ix_(r, r)], a[np.ix_(r, b)])
    ix = {k: i for i, k in enumerate(NAMES)}
    print(" ".join(f"{name}={aq[ix[i], ix[j]]:+.4f}" for name, i, j in PAIRS))
    ev = np.sort_complex(np.linalg.eigvals(aq[:8, :8]))
    print("quasi-static body poles (1/s):", " ".join(f"{z.real:+.3f}{z.imag:+.3f}i" for z in ev))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
