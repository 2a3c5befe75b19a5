"""Cost of the feasible-support-wrench polyhedron (thesis Sec. 3.6); prints JSON.

For contact configurations of the TORO-like robot with 2, 3 and 4 contacts
(feet; feet + a hand on a side wall; feet + hand + knee pad on the ground,
coplanar; two feet + two knee pads; feet + hand + a tilted, raised knee pad,
general position) it reports

* ``build_s``: wall time of ``FeasibleWrenchPolyhedron(contacts)`` with all
  caches cleared (median of ``--repeats``), and the representation sizes
  (vertices, extreme rays, facets) and which conversion gave the rows;
* ``support_polygon_s`` and the number of polygon vertices;
* ``contains_us`` / ``margin_us``: one (3.51) check of a CoM wrench at a CoM
  position (scalar call), and per sample for a batch of 1000;
* ``cache_hit_us``: a :func:`feasible_wrench_polyhedron` call that hits.

    python benchmarks/bench_feasibility.py [--repeats 3] [--checks 20000]
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from importlib import metadata

import numpy as np

from wbc_bench.wbc.contacts import PointContact, RectangularContact
from wbc_bench.wbc.feasibility import (
    FeasibleWrenchPolyhedron,
    clear_cache,
    feasible_wrench_polyhedron,
)
from wbc_bench.robots.toro_like import KNEE_PAD, SOLE_PX, SOLE_PY, TORO_MASS
from wbc_bench.wbc.spatial import exp_so3

I3 = np.eye(3)
R_WALL = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # normal -y


def configurations() -> dict[str, list]:
    foot = RectangularContact(SOLE_PX[0], SOLE_PX[1], SOLE_PY[0], SOLE_PY[1], 0.5, 50.0)
    knee = RectangularContact(-KNEE_PAD[1] / 2, KNEE_PAD[1] / 2, -KNEE_PAD[0] / 2,
                              KNEE_PAD[0] / 2, 0.5, 20.0)
    hand = PointContact(20.0)
    feet = [(foot, I3, np.array([0.0, 0.1, 0.0])), (foot, I3, np.array([0.0, -0.1, 0.0]))]
    wall = (hand, R_WALL, np.array([0.0, 0.6, 1.35]))
    return {
        "2_feet": feet,
        "3_feet_hand_wall": feet + [wall],
        "4_feet_hand_knee": feet + [wall, (knee, I3, np.array([0.45, 0.1, 0.0]))],
        "4_feet_two_knees": feet + [(knee, I3, np.array([0.45, 0.1, 0.0])),
                                    (knee, I3, np.array([0.45, -0.1, 0.0]))],
        "4_feet_hand_tilted_knee": feet + [
            (hand, R_WALL, np.array([0.15, 0.6, 1.35])),
            (knee, exp_so3(np.array([0.0, -0.3, 0.2])), np.array([0.42, 0.12, 0.18]))],
    }


def time_per_call(fn, n: int) -> float:
    fn()
    t0 = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t0) / n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--checks", type=int, default=20000)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    W = TORO_MASS * 9.81
    out: dict = {
        "benchmark": "feasibility",
        "python": platform.python_version(),
        "numpy": np.__version__,
        "pycddlib": metadata.version("pycddlib-standalone"),
        "machine": platform.machine(),
        "results": {},
    }
    for name, contacts in configurations().items():
        times = []
        for _ in range(args.repeats):
            clear_cache()
            t0 = time.perf_counter()
            P = FeasibleWrenchPolyhedron(contacts)
            times.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        poly = P.support_polygon(TORO_MASS)
        t_poly = time.perf_counter() - t0

        x_c = np.array([0.02, 0.01, 0.9])
        F = np.array([0.0, 0.0, W, 5.0, -3.0, 1.0])
        Fs = np.array([0, 0, W, 0, 0, 0]) + rng.normal(size=(1000, 6)) * [30, 30, 80, 8, 8, 3]
        xs = x_c + rng.normal(size=(1000, 3)) * 0.03
        t_contains = time_per_call(lambda: P.contains(F, x_c), args.checks)
        t_margin = time_per_call(lambda: P.margin(F, x_c), max(1, args.checks // 4))
        t_contains_b = time_per_call(lambda: P.contains(Fs, xs), 20) / Fs.shape[0]
        t_margin_b = time_per_call(lambda: P.margin(Fs, xs), 5) / Fs.shape[0]
        clear_cache()
        feasible_wrench_polyhedron(contacts)
        t_hit = time_per_call(lambda: feasible_wrench_polyhedron(contacts), 2000)
        out["results"][name] = {
            "n_contacts": len(contacts),
            "build_s": round(statistics.median(times), 4),
            "build_s_all": [round(t, 4) for t in times],
            "method": P.method,
            "n_vertices": P.n_vertices,
            "n_rays": P.n_rays,
            "n_facets": P.n_facets,
            "n_equalities": P.n_equalities,
            "support_polygon_s": round(t_poly, 4),
            "support_polygon_vertices": int(poly.vertices.shape[0]),
            "support_polygon_area_m2": round(poly.area, 5),
            "contains_us": round(1e6 * t_contains, 2),
            "margin_us": round(1e6 * t_margin, 2),
            "contains_batch_us_per_sample": round(1e6 * t_contains_b, 3),
            "margin_batch_us_per_sample": round(1e6 * t_margin_b, 3),
            "cache_hit_us": round(1e6 * t_hit, 2),
        }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
