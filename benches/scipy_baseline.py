"""scipy baselines for benches/mdof.rs, on the same models, timed here.

Run in a virtualenv with numpy and scipy: `python benches/scipy_baseline.py`.
Prints the median of repeated runs in milliseconds.
"""

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from timing import median_ms


def chain(n, dashpot_on_first=0.0):
    m = np.array([1.0 + (i % 7) / 7.0 for i in range(n)])
    k = np.zeros((n, n))
    c = np.zeros((n, n))
    k[0, 0] += 2.0
    c[0, 0] += dashpot_on_first
    for i in range(n - 1):
        s = 1.0 + (i % 3)
        k[i, i] += s
        k[i + 1, i + 1] += s
        k[i, i + 1] -= s
        k[i + 1, i] -= s
    k[n - 1, n - 1] += 1.5
    return np.diag(m), k, c


def main():
    rng = np.random.default_rng(42)
    for n in (100, 500, 1000):
        b = rng.random((n, n)) - 0.5
        k = b @ b.T + np.eye(n)
        c = rng.random((n, n)) - 0.5
        m = c @ c.T + np.eye(n) * n
        print(f"dense_modal n={n}: scipy.linalg.eigh(K, M) {median_ms(lambda: sla.eigh(k, m), 5):.1f} ms")

    n = 100_000
    masses = np.array([1.0 + (i % 7) / 7.0 for i in range(n)])
    main = np.zeros(n)
    off = np.array([1.0 + (i % 3) for i in range(n - 1)])
    main[0] += 2.0
    main[:-1] += off
    main[1:] += off
    K = sp.diags([main, -off, -off], [0, -1, 1], format="csc")
    M = sp.diags(masses, format="csc")
    print(f"sparse_modal 10 lowest of 1e5: eigsh(K, 10, M, sigma=0) {median_ms(lambda: spla.eigsh(K, 10, M, sigma=0), 3):.1f} ms")

    n = 200
    omegas = 0.01 + np.arange(1000) * 0.003
    Mm, Kk, _ = chain(n)
    C = 0.01 * Mm + 0.01 * Kk
    f = np.zeros(n)
    f[0] = 1.0


    def modal_superposition():
        lam, phi = sla.eigh(Kk, Mm)
        d = np.diag(phi.T @ C @ phi)
        g = phi.T @ f
        den = lam[None, :] - omegas[:, None] ** 2 + 1j * omegas[:, None] * d[None, :]
        return (g[None, :] / den) @ phi.T


    print(f"sweep n=200 x 1000 classical: scipy modal superposition {median_ms(modal_superposition, 5):.1f} ms")
    _, _, Cg = chain(n, 0.5)


    def pointwise_lu():
        return [sla.solve(Kk - w * w * Mm + 1j * w * Cg, f) for w in omegas]


    print(f"sweep n=200 x 1000 non-classical: scipy pointwise solve {median_ms(pointwise_lu, 3):.1f} ms")

    n = 50
    Mm, Kk, Cg = chain(n, 0.3)
    Cg = Cg + 0.01 * Kk
    Minv = np.linalg.inv(Mm)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ Kk, -Minv @ Cg]])
    y0 = np.concatenate([np.sin(np.arange(n) * 0.3), np.zeros(n)])


    def expm_stepping():
        phi = sla.expm(A * 0.01)
        out = np.empty((10_000, 2 * n))
        y = y0
        for i in range(10_000):
            out[i] = y
            y = phi @ y
        return out


    print(f"free response n=50 x 1e4: scipy expm stepping {median_ms(expm_stepping, 5):.1f} ms")


if __name__ == "__main__":
    main()
