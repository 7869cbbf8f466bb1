#!/usr/bin/python3
"""Runs sphx and its peers on the same particles, checks that their numbers agree, prints the ratios.

  bench/peers/compare_peers.py [--sphx build/release/app/cli/sphx] [--N 10000] [--rc 0.25]
                               [--gamma 1.6666666666666667] [--h 0.05,0.15] [--repeat 7]

Then times `sphx bench sweep` on the same particles, against one PySPH whole field at the largest h.

Peers (Debian packages, run with /usr/bin/python3): PySPH 1.0b1 (python3-pysph, OpenMP) computes the
same density, eq. (4), and pressure field, eq. (3); VTK 9.1's vtkSPHInterpolator (python3-vtk9)
computes the density. Each tool times its own evaluation (median of --repeat runs) in the same run.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def last_json(cmd):
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout.strip().splitlines()
    return json.loads(out[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sphx", default=os.path.join(ROOT, "build", "release", "app", "cli", "sphx"))
    ap.add_argument("--N", type=int, default=10000)
    ap.add_argument("--rc", type=float, default=0.25)
    ap.add_argument("--gamma", type=float, default=5.0 / 3.0)
    ap.add_argument("--h", default="0.05,0.15")
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()
    py = "/usr/bin/python3"
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        parts = os.path.join(tmp, "particles.csv")
        subprocess.run([a.sphx, "sample", "--N", str(a.N), "--rc", str(a.rc), "--seed", str(a.seed), "--out", parts],
                       check=True, capture_output=True)
        for h in [float(v) for v in a.h.split(",")]:
            ours_csv, pysph_csv, vtk_csv = (os.path.join(tmp, f"{k}_{h}.csv") for k in ("ours", "pysph", "vtk"))
            subprocess.run([a.sphx, "field", "--particles", parts, "--rc", str(a.rc), "--gamma", repr(a.gamma),
                            "--h", repr(h), "--out", ours_csv], check=True, capture_output=True)
            ours_t = last_json([a.sphx, "bench", "field", "--particles", parts, "--gamma", repr(a.gamma), "--h", repr(h),
                                "--repeat", str(a.repeat)])
            pysph_t = last_json([py, os.path.join(HERE, "pysph_field.py"), "--particles", parts, "--gamma", repr(a.gamma),
                                 "--h", repr(h), "--repeat", str(a.repeat), "--out", pysph_csv])
            vtk_t = last_json([py, os.path.join(HERE, "vtk_density.py"), "--particles", parts, "--h", repr(h),
                               "--repeat", str(a.repeat), "--out", vtk_csv])
            ours = np.genfromtxt(ours_csv, delimiter=",", names=True)
            g = np.column_stack([ours["gx"], ours["gy"], ours["gz"]])
            ps = np.loadtxt(pysph_csv, delimiter=",", skiprows=1)
            vt = np.loadtxt(vtk_csv, skiprows=1)
            gnorm = np.linalg.norm(g, axis=1)
            scale = np.where(gnorm > 0, gnorm, 1.0)
            row = {
                "h": h,
                "mean_neighbours": ours_t["mean_neighbours"],
                "sphx_median_s": ours_t["median_s"],
                "pysph_median_s": pysph_t["median_s"],
                "vtk_density_median_s": vtk_t["median_s"],
                "pysph_over_sphx": pysph_t["median_s"] / ours_t["median_s"],
                "vtk_density_over_sphx_field": vtk_t["median_s"] / ours_t["median_s"],
                "rho_max_rel_diff_pysph": float(np.max(np.abs(ps[:, 0] / ours["rho"] - 1))),
                "rho_max_rel_diff_vtk": float(np.max(np.abs(vt / ours["rho"] - 1))),
                "field_max_rel_diff_pysph": float(np.max(np.linalg.norm(ps[:, 1:] - g, axis=1) / scale)),
                "field_median_rel_diff_pysph": float(np.median(np.linalg.norm(ps[:, 1:] - g, axis=1) / scale)),
                "threads": ours_t["threads"],
            }
            results.append(row)
            print(f"h = {h}: {row['mean_neighbours']:.0f} neighbours; sphx {row['sphx_median_s'] * 1e3:.2f} ms, "
                  f"PySPH {row['pysph_median_s'] * 1e3:.2f} ms ({row['pysph_over_sphx']:.1f}x), VTK density "
                  f"{row['vtk_density_median_s'] * 1e3:.2f} ms ({row['vtk_density_over_sphx_field']:.1f}x the sphx "
                  f"whole field); rho agrees to {row['rho_max_rel_diff_pysph']:.1e} (PySPH), "
                  f"{row['rho_max_rel_diff_vtk']:.1e} (VTK); grad P/rho to {row['field_max_rel_diff_pysph']:.1e} "
                  f"(PySPH, max relative)")
            ok = row["rho_max_rel_diff_pysph"] < 1e-10 and row["rho_max_rel_diff_vtk"] < 1e-10 and \
                row["field_max_rel_diff_pysph"] < 1e-8
            if not ok:
                print("the peers disagree with sphx", file=sys.stderr)
                print(json.dumps({"workload": "peers", "agree": False, "results": results}))
                return 1
        # The sweep (all E(h) curves and both optima for 90 probes) against one PySPH whole field at the
        # largest h, on the same particles in the same run (the sweep issue's yardstick).
        sweep = last_json([a.sphx, "bench", "sweep", "--particles", parts, "--rc", str(a.rc), "--gamma", repr(a.gamma),
                           "--repeat", str(a.repeat)])
    top = max(results, key=lambda r: r["h"])
    sweep_row = {
        "sweep_median_s": sweep["median_s"],
        "regamma_median_s": sweep["regamma_median_s"],
        "pysph_field_h": top["h"],
        "pysph_field_median_s": top["pysph_median_s"],
        "sweep_over_pysph_field": sweep["median_s"] / top["pysph_median_s"],
        "regamma_over_pysph_field": sweep["regamma_median_s"] / top["pysph_median_s"],
    }
    print(f"sweep ({sweep['probes']:.0f} probes x {sweep['grid_values']:.0f} h values, both optima): "
          f"{sweep['median_s'] * 1e3:.1f} ms = {sweep_row['sweep_over_pysph_field']:.2f} x one PySPH field at "
          f"h = {top['h']}; after a change of gamma {sweep['regamma_median_s'] * 1e3:.1f} ms = "
          f"{sweep_row['regamma_over_pysph_field']:.3f} x")
    print(json.dumps({"workload": "peers", "agree": True, "n": a.N, "results": results, "sweep": sweep_row}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
