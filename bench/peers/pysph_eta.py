#!/usr/bin/python3
"""PySPH peer for the eta rule: the summation density with the smoothing length iterated until
h = eta (m/rho)^(1/3) (pysph.sph.gas_dynamics.basic.SummationDensity with density_iterations, the
Newton-Raphson scheme of Price's variable-h SPH), on a particle CSV.

Run with Debian's /usr/bin/python3 (python3-pysph 1.0b1). Prints one JSON line with the median time of
--repeat evaluations (each from the same starting h) and, with --out, writes h and rho per particle.
"""
import argparse
import json
import os
import statistics
import sys
import time

import numpy as np
from compyle.config import get_config
from pysph.base.kernels import CubicSpline
from pysph.base.utils import get_particle_array_gasd
from pysph.sph.equation import Group
from pysph.sph.gas_dynamics.basic import SummationDensity
from pysph.tools.sph_evaluator import SPHEvaluator


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--particles", required=True)
    ap.add_argument("--eta", type=float, default=1.2)
    ap.add_argument("--h0", type=float, default=0.05, help="the starting h of every particle")
    ap.add_argument("--htol", type=float, default=1e-10, help="PySPH's relative tolerance on h")
    ap.add_argument("--mass", type=float, default=1.0)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--out", help="CSV with h,rho per particle")
    a = ap.parse_args()

    xyz = np.loadtxt(a.particles, delimiter=",", skiprows=1, usecols=(0, 1, 2))
    n = len(xyz)
    pa = get_particle_array_gasd(name="fluid", x=xyz[:, 0], y=xyz[:, 1], z=xyz[:, 2], m=np.full(n, a.mass / n),
                                 h=np.full(n, a.h0), h0=np.full(n, a.h0))
    cfg = get_config()
    cfg.use_openmp = True
    eqs = [Group(equations=[SummationDensity(dest="fluid", sources=["fluid"], dim=3, density_iterations=True,
                                             k=a.eta, htol=a.htol)],
                 update_nnps=True, iterate=True, max_iterations=500)]
    ev = SPHEvaluator(arrays=[pa], equations=eqs, dim=3, kernel=CubicSpline(dim=3))
    times = []
    for _ in range(a.repeat):
        pa.h[:] = a.h0
        pa.h0[:] = a.h0
        pa.converged[:] = 0
        t = time.perf_counter()
        ev.evaluate()
        times.append(time.perf_counter() - t)
    if a.out:
        np.savetxt(a.out, np.column_stack([pa.h, pa.rho]), delimiter=",", header="h,rho", comments="", fmt="%.17g")
    print(json.dumps({"peer": "pysph", "workload": "eta", "version": "1.0b1", "n": n, "eta": a.eta,
                      "threads": int(os.environ.get("OMP_NUM_THREADS", os.cpu_count())),
                      "median_s": statistics.median(times), "min_s": min(times)}))


if __name__ == "__main__":
    sys.exit(main())
