#!/usr/bin/env python3
"""Young's modulus and Poisson's ratio of the LPS peridynamic solid (core/physics/
peridynamics.hpp) in the interior of a cubic lattice, for several bond horizons: the
uniaxial stress along a lattice axis is found by minimising the bond energy over the
lateral strain. docs/physics.md ("Solid", horizon) quotes its output."""
import itertools, math

E0, NU = 1e5, 0.25
K, MU = E0 / (3 * (1 - 2 * NU)), E0 / (2 * (1 + NU))


def bonds(delta):
    r = int(math.ceil(delta))
    return [v for v in itertools.product(range(-r, r + 1), repeat=3)
            if v != (0, 0, 0) and sum(t * t for t in v) <= delta * delta * (1 + 1e-6)]


def energy(b, delta, m, strain):
    W, th = 0.0, 0.0
    ext = []
    for v in b:
        x = math.sqrt(sum(t * t for t in v))
        e = sum(v[i] * strain[i][j] * v[j] for i in range(3) for j in range(3)) / x
        ext.append((x, e))
        th += (delta / x) * x * e
    th *= 3 / m
    W = K * th * th / 2
    for x, e in ext:
        ed = e - th * x / 3
        W += 15 * MU / m / 2 * (delta / x) * ed * ed
    return W


for delta in (2.0, 2.5, 3.0):
    b = bonds(delta)
    m = sum((delta / math.sqrt(sum(t * t for t in v))) * sum(t * t for t in v) for v in b)
    eps = 1e-3
    W, eta = min((energy(b, delta, m, [[eps, 0, 0], [0, -eps * k / 2000, 0],
                                       [0, 0, -eps * k / 2000]]), eps * k / 2000)
                 for k in range(0, 1001))
    print(f"horizon {delta} spacings: {len(b)} bonds, E_100 / E = {2 * W / eps**2 / E0:.4f}, "
          f"nu = {eta / eps:.4f}")
