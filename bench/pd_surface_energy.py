#!/usr/bin/env python3
"""Why a thin peridynamic bar was too stiff (issue 3, `elastic_bar`), and what fixed it (the
"+A+C" model below is what core/physics/peridynamics_fit.cpp fits, without its bounds).

A bar of n x n particles (cubic lattice, horizon 2.5 spacings, bonds as in
core/scene/particles.cpp) is given the exact uniaxial-stress strain along its axis
(eps, -nu eps, -nu eps). For each particle of the cross-section the LPS strain energy of
core/physics/peridynamics.hpp is compared with the interior's; the mean over the section
bounds the bar's stiffness excess from above (the exact field is only a trial field).
Three models:
  lps      the solver's: theta = (3 / m) sum omega x e V, scalar shear factor c_p;
  +A       theta = sum a_q omega x e V, a_q = n^T A n with the 6 components of A fitted so
           that theta = tr(eps) for every homogeneous strain (sum a_q omega x^2 V n n^T = I);
  +A+C     and the deviatoric weight c_q = n^T C n fitted (least squares, 15 equations) so
           that the deviatoric energy is mu eps_d : eps_d for every deviatoric strain.
Usage: bench/pd_surface_energy.py [n ...]   (pure Python, a few seconds per n)."""
import itertools, math, sys

E0, NU, DELTA = 1e5, 0.25, 2.5
K, MU = E0 / (3 * (1 - 2 * NU)), E0 / (2 * (1 + NU))
ALL = [v for v in itertools.product(range(-3, 4), repeat=3)
       if v != (0, 0, 0) and sum(t * t for t in v) <= DELTA * DELTA * (1 + 1e-6)]
PAIRS = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]
R2, R6 = 1 / math.sqrt(2), 1 / math.sqrt(6)
DEV = [[[0, R2, 0], [R2, 0, 0], [0, 0, 0]], [[0, 0, 0], [0, 0, R2], [0, R2, 0]],
       [[0, 0, R2], [0, 0, 0], [R2, 0, 0]], [[R2, 0, 0], [0, -R2, 0], [0, 0, 0]],
       [[R6, 0, 0], [0, R6, 0], [0, 0, -2 * R6]]]


def unit(v):
    x = math.sqrt(sum(t * t for t in v))
    return x, [t / x for t in v]


def quad(n, M):
    return sum(n[i] * M[i][j] * n[j] for i in range(3) for j in range(3))


def solve(A, b):
    m = len(b)
    M = [row[:] + [b[i]] for i, row in enumerate(A)]
    for c in range(m):
        p = max(range(c, m), key=lambda r: abs(M[r][c]))
        M[c], M[p] = M[p], M[c]
        for r in range(m):
            if r != c:
                f = M[r][c] / M[c][c]
                for k in range(c, m + 1):
                    M[r][k] -= f * M[c][k]
    return [M[i][m] / M[i][i] for i in range(m)]


def sym(sol):
    T = [[0.0] * 3 for _ in range(3)]
    for c, (a, b) in enumerate(PAIRS):
        T[a][b] = T[b][a] = sol[c]
    return T


def feature(n):
    return [n[a] * n[b] * (1 if a == b else 2) for a, b in PAIRS]


def weighted_volume(bonds):
    return sum((DELTA / x) * x * x for x, _ in map(unit, bonds))


def shear_factor(bonds, m, A):
    s = 0.0
    for E in DEV:
        th = sum(quad(n, A) * (DELTA / x) * x * x * quad(n, E) for x, n in map(unit, bonds))
        for x, n in map(unit, bonds):
            s += (DELTA / x) * (x * quad(n, E) - th * x / 3) ** 2
    return 2 * m / (3 * s)


def dilation_tensor(bonds):
    rows = [[0.0] * 6 for _ in range(6)]
    for x, n in map(unit, bonds):
        w, f = (DELTA / x) * x * x, feature(n)
        for r, (i, j) in enumerate(PAIRS):
            for c in range(6):
                rows[r][c] += w * n[i] * n[j] * f[c]
    return sym(solve(rows, [1.0 if i == j else 0.0 for i, j in PAIRS]))


def deviatoric_tensor(bonds, m):
    eqs, rhs = [], []
    for k in range(5):
        for l in range(k, 5):
            row = [0.0] * 6
            for x, n in map(unit, bonds):
                g = 15 / (2 * m) * (DELTA / x) * x * x * quad(n, DEV[k]) * quad(n, DEV[l])
                row = [r + g * f for r, f in zip(row, feature(n))]
            eqs.append(row)
            rhs.append(1.0 if k == l else 0.0)
    N = [[sum(r[i] * r[j] for r in eqs) for j in range(6)] for i in range(6)]
    y = [sum(r[i] * b for r, b in zip(eqs, rhs)) for i in range(6)]
    return sym(solve(N, y))


def energy(bonds, model, strain):
    m = weighted_volume(bonds)
    lps = [[3 / m if i == j else 0.0 for j in range(3)] for i in range(3)]
    A = lps if model == "lps" else dilation_tensor(bonds)
    C = deviatoric_tensor(bonds, m) if model == "+A+C" else None
    c_p = shear_factor(bonds, m, A)
    th = sum(quad(n, A) * (DELTA / x) * x * x * quad(n, strain) for x, n in map(unit, bonds))
    w = K * th * th / 2
    for x, n in map(unit, bonds):
        c = quad(n, C) if C else c_p
        w += 15 * MU * c / (2 * m) * (DELTA / x) * (x * quad(n, strain) - th * x / 3) ** 2
    return w


def main(sizes):
    nu = 0.249  # the interior lattice's Poisson ratio at this horizon (pd_lattice_moduli.py)
    strain = [[1e-3, 0, 0], [0, -nu * 1e-3, 0], [0, 0, -nu * 1e-3]]
    for n in sizes:
        out = []
        for model in ("lps", "+A", "+A+C"):
            inner = energy(ALL, model, strain)
            tot = sum(energy([v for v in ALL if 0 <= y + v[1] < n and 0 <= z + v[2] < n],
                             model, strain) / inner for y in range(n) for z in range(n))
            out.append(f"{model} {tot / n / n:.3f}")
        print(f"{n:2d} across: mean energy / interior under uniaxial stress: " + ", ".join(out))


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [4, 8, 16])
