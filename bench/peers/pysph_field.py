#!/usr/bin/python3
"""PySPH peer: the same whole field (SPH density, eq. 4, then the pressure field, eq. 3) on a particle CSV.

Run with Debian's /usr/bin/python3 (python3-pysph 1.0b1). Prints one JSON line with the median time of
--repeat evaluations and, with --out, writes rho and grad P/rho per particle for comparison.
"""
import argparse
import json
import os
import statistics
import sys
import time

import numpy as np
from compyle.config import get_config
from pysph.base import kernels as pysph_kernels
from pysph.base.utils import get_particle_array
from pysph.sph.basic_equations import SummationDensity
from pysph.sph.equation import Equation, Group
from pysph.tools.sph_evaluator import SPHEvaluator


# PySPH's kernels with the support and 3-D normalisation of sphx's (kernel.hpp); PySPH has no quartic M5.
KERNELS = {"m4": "CubicSpline", "m6": "QuinticSpline", "wendland-c2": "WendlandQuintic",
           "wendland-c4": "WendlandQuinticC4", "wendland-c6": "WendlandQuinticC6"}


class Polytrope(Equation):
    """P = K rho^gamma, stored per particle before the force loop."""

    def __init__(self, dest, sources, K, gamma):
        self.K = K
        self.gamma = gamma
        super().__init__(dest, sources)

    def initialize(self, d_idx, d_p, d_rho):
        d_p[d_idx] = self.K * pow(d_rho[d_idx], self.gamma)


class PressureField(Equation):
    """(grad P / rho)_i = sum_j m_j (P_i/rho_i^2 + P_j/rho_j^2) grad_i W_ij, eq. (3) with m_j."""

    def initialize(self, d_idx, d_au, d_av, d_aw):
        d_au[d_idx] = 0.0
        d_av[d_idx] = 0.0
        d_aw[d_idx] = 0.0

    def loop(self, d_idx, s_idx, d_p, s_p, d_rho, s_rho, s_m, d_au, d_av, d_aw, DWIJ):
        f = s_m[s_idx] * (d_p[d_idx] / (d_rho[d_idx] * d_rho[d_idx]) + s_p[s_idx] / (s_rho[s_idx] * s_rho[s_idx]))
        d_au[d_idx] += f * DWIJ[0]
        d_av[d_idx] += f * DWIJ[1]
        d_aw[d_idx] += f * DWIJ[2]


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--particles", required=True)
    ap.add_argument("--gamma", type=float, required=True)
    ap.add_argument("--h", type=float, required=True)
    ap.add_argument("--mass", type=float, default=1.0)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--threads", type=int, default=0, help="0: OpenMP's default")
    ap.add_argument("--out", help="CSV with rho,gx,gy,gz per particle")
    ap.add_argument("--kernel", default="m4", choices=sorted(KERNELS), help="sphx's kernel name")
    a = ap.parse_args()

    xyz = np.loadtxt(a.particles, delimiter=",", skiprows=1, usecols=(0, 1, 2))
    n = len(xyz)
    pa = get_particle_array(name="fluid", x=xyz[:, 0], y=xyz[:, 1], z=xyz[:, 2], m=np.full(n, a.mass / n),
                            h=np.full(n, a.h), rho=np.zeros(n), p=np.zeros(n))
    for prop in ("au", "av", "aw"):
        if prop not in pa.properties:
            pa.add_property(prop)
    cfg = get_config()
    cfg.use_openmp = True
    if a.threads > 0:
        os.environ["OMP_NUM_THREADS"] = str(a.threads)
    eqs = [Group(equations=[SummationDensity(dest="fluid", sources=["fluid"])]),
           Group(equations=[Polytrope(dest="fluid", sources=None, K=1.0, gamma=a.gamma),
                            PressureField(dest="fluid", sources=["fluid"])])]
    t0 = time.perf_counter()
    ev = SPHEvaluator(arrays=[pa], equations=eqs, dim=3, kernel=getattr(pysph_kernels, KERNELS[a.kernel])(dim=3))
    setup_s = time.perf_counter() - t0
    times = []
    for _ in range(a.repeat):
        t = time.perf_counter()
        ev.evaluate()
        times.append(time.perf_counter() - t)
    if a.out:
        np.savetxt(a.out, np.column_stack([pa.rho, pa.au, pa.av, pa.aw]), delimiter=",", header="rho,gx,gy,gz",
                   comments="", fmt="%.17g")
    print(json.dumps({"peer": "pysph", "version": "1.0b1", "n": n, "h": a.h, "kernel": a.kernel, "threads": int(os.environ.get("OMP_NUM_THREADS", os.cpu_count())),
                      "median_s": statistics.median(times), "min_s": min(times), "setup_s": setup_s}))


if __name__ == "__main__":
    sys.exit(main())
