#!/usr/bin/env python3
"""Density-solver variants on tank-at-rest and dam-break scenes (docs/validation.md).

usage: bench/solver_sweep.py PEC OUTDIR [--backend cuda] [--precision double] [--only NAME,...]
Writes one scene per (case, variant) under OUTDIR, runs it with `pec run`, and prints the
last frame's max speed, density errors and mean solver iterations, with the run's status.
"""
import argparse, csv, json, os, subprocess, sys, time

VARIANTS = {
    "clamped": {"density_scheme": "clamped", "relaxation": 1.0, "chebyshev": 0.0},
    "proj_w0.5": {"density_scheme": "projected", "relaxation": 0.5},
    "proj_w0.7": {"density_scheme": "projected", "relaxation": 0.7},
    "proj_w0.5_cheb0.9": {"density_scheme": "projected", "relaxation": 0.5, "chebyshev": 0.9},
    "proj_w0.5_cheb0.95": {"density_scheme": "projected", "relaxation": 0.5, "chebyshev": 0.95},
    "proj_w0.5_cheb0.97": {"density_scheme": "projected", "relaxation": 0.5, "chebyshev": 0.97},
    "proj_w0.5_cheb0.99": {"density_scheme": "projected", "relaxation": 0.5, "chebyshev": 0.99},
    "proj_w0.7_cheb0.95": {"density_scheme": "projected", "relaxation": 0.7, "chebyshev": 0.95},
}


def hydrostatic(dx):
    w, depth = 0.1, 0.2
    return {
        "name": f"hydrostatic_{dx}", "spacing": dx,
        "domain": {"min": [-0.05] * 3, "max": [w + 0.05, depth + 0.15, w + 0.05]},
        "time": {"end": 2.0, "frame_dt": 0.1, "dt_max": 0.004},
        "fluids": [{"name": "water", "density": 1000.0, "viscosity": 1e-3,
                    "shape": {"type": "box", "min": [0, 0, 0], "max": [w, depth, w]}}],
        "boundaries": [{"name": "tank", "layers": 2,
                        "shape": {"type": "box_container", "min": [0, 0, 0],
                                  "max": [w, depth + 0.1, w]}}],
    }


def dam_break(dx, end):
    here = os.path.dirname(os.path.abspath(__file__))
    s = json.load(open(os.path.join(here, "..", "scenes", "dam_break.json")))
    s["name"] = f"dam_break_{dx}"
    s["spacing"] = dx
    s["time"]["end"] = end
    return s


CASES = {
    "hydro_1cm": lambda: hydrostatic(0.01),
    "hydro_5mm": lambda: hydrostatic(0.005),
    "dam_2cm": lambda: dam_break(0.02, 2.0),
    "dam_8mm": lambda: dam_break(0.008, 0.6),
    "dam_4mm": lambda: dam_break(0.004, 0.4),
}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("pec")
    ap.add_argument("out")
    ap.add_argument("--backend", default="cuda")
    ap.add_argument("--precision", default="double")
    ap.add_argument("--only", default="")
    ap.add_argument("--variants", default="")
    a = ap.parse_args()
    cases = a.only.split(",") if a.only else list(CASES)
    variants = a.variants.split(",") if a.variants else list(VARIANTS)
    print(f"{'case':10} {'variant':20} {'t':>6} {'max_v':>8} {'max_err':>9} {'avg_comp':>9} "
          f"{'iters':>6} {'wall_s':>7} status")
    for c in cases:
        for v in variants:
            scene = CASES[c]()
            scene.setdefault("solver", {}).update(VARIANTS[v])
            d = os.path.join(a.out, f"{c}_{v}")
            os.makedirs(d, exist_ok=True)
            path = os.path.join(d, "scene.json")
            json.dump(scene, open(path, "w"), indent=1)
            t0 = time.time()
            r = subprocess.run([a.pec, "run", path, "--backend", a.backend, "--precision",
                                a.precision, "--out", os.path.join(d, "run"), "--quiet"],
                               capture_output=True, text=True)
            wall = time.time() - t0
            rows = list(csv.DictReader(open(os.path.join(d, "run", "stats.csv"))))
            last = rows[-1]
            iters = sum(float(x["pressure_iterations"]) for x in rows[1:]) / max(1, len(rows) - 1)
            status = "ok" if r.returncode == 0 else r.stderr.strip().splitlines()[0][:90]
            print(f"{c:10} {v:20} {float(last['time']):6.3f} {float(last['max_speed']):8.4f} "
                  f"{float(last['max_density_error']):9.2e} "
                  f"{float(last['avg_compression_outside']):9.2e} {iters:6.1f} {wall:7.1f} "
                  f"{status}", flush=True)
            for f in os.listdir(os.path.join(d, "run", "frames")) if os.path.isdir(
                    os.path.join(d, "run", "frames")) else []:
                os.remove(os.path.join(d, "run", "frames", f))


if __name__ == "__main__":
    sys.exit(main())
