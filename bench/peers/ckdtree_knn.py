#!/usr/bin/python3
"""scipy peer: cKDTree's k-nearest query on a particle CSV, the search usual SPH needs (k = count + 2:
the particle itself and the (count+1)-th other, whose distances fix 2h). Prints one JSON line with the
median of --repeat queries over all particles (the tree is built once, outside the timing).
"""
import argparse
import json
import os
import statistics
import sys
import time

import numpy as np
from scipy.spatial import cKDTree


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--particles", required=True)
    ap.add_argument("--k", type=int, default=66)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--workers", type=int, default=os.cpu_count())
    a = ap.parse_args()
    xyz = np.loadtxt(a.particles, delimiter=",", skiprows=1, usecols=(0, 1, 2))
    tree = cKDTree(xyz)
    times = []
    for _ in range(a.repeat):
        t = time.perf_counter()
        tree.query(xyz, k=a.k, workers=a.workers)
        times.append(time.perf_counter() - t)
    print(json.dumps({"peer": "scipy", "workload": "knn", "version": __import__("scipy").__version__, "n": len(xyz),
                      "k": a.k, "workers": a.workers, "median_s": statistics.median(times), "min_s": min(times)}))


if __name__ == "__main__":
    sys.exit(main())
