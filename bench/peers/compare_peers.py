#!/usr/bin/python3
"""Runs sphx and its peers on the same particles, checks that their numbers agree, prints the ratios.

  bench/peers/compare_peers.py [--sphx build/release/app/cli/sphx] [--N 10000] [--rc 0.25]
                               [--gamma 1.6666666666666667] [--h 0.05,0.15] [--repeat 7]

Then times `sphx bench sweep` on the same particles, against one PySPH whole field at the largest h;
the eta rule h = eta (m/rho)^(1/3) (`sphx bench eta`) against PySPH's iterated summation density on
the same particles; and usual SPH (`sphx bench usual`: tree, search for each particle's 64 nearest,
density and force) at N = --big against scipy's cKDTree k = 66 query alone (tree build not counted),
the time per pair term with 8 and with 600 neighbours at N = 3000, and N = 10^3 ... --big at 64
neighbours (how close to linear).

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


def compare_kernels(a, py, tmp, parts):
    """Every kernel's rho and grad P/rho (sphx field --kernel) against PySPH's kernel of the same name and
    convention, and rho against VTK's where VTK has it, at one h per kernel holding about 100 neighbours."""
    pysph_names = {"m4", "m6", "wendland-c2", "wendland-c4", "wendland-c6"}
    vtk_names = {"m4", "m5", "m6", "wendland-c2"}
    support = {"m5": 2.5, "m6": 3.0}
    rows, ok = [], True
    h0 = float(a.h.split(",")[0])
    for k in ["m4", "m5", "m6", "wendland-c2", "wendland-c4", "wendland-c6"]:
        h = h0 * 2.0 / support.get(k, 2.0)  # the same support radius, so about the same neighbours
        ours_csv = os.path.join(tmp, f"ours_{k}.csv")
        subprocess.run([a.sphx, "field", "--particles", parts, "--rc", str(a.rc), "--gamma", repr(a.gamma), "--h",
                        repr(h), "--kernel", k, "--out", ours_csv], check=True, capture_output=True)
        ours = np.genfromtxt(ours_csv, delimiter=",", names=True)
        g = np.column_stack([ours["gx"], ours["gy"], ours["gz"]])
        gnorm = np.linalg.norm(g, axis=1)
        scale = np.where(gnorm > 0, gnorm, 1.0)
        row = {"kernel": k, "h": h, "mean_neighbours": float(np.mean(ours["n_ngb"]))}
        if k in pysph_names:
            pysph_csv = os.path.join(tmp, f"pysph_{k}.csv")
            last_json([py, os.path.join(HERE, "pysph_field.py"), "--particles", parts, "--gamma", repr(a.gamma),
                       "--h", repr(h), "--repeat", "1", "--kernel", k, "--out", pysph_csv])
            ps = np.loadtxt(pysph_csv, delimiter=",", skiprows=1)
            row["rho_max_rel_diff_pysph"] = float(np.max(np.abs(ps[:, 0] / ours["rho"] - 1)))
            row["field_max_rel_diff_pysph"] = float(np.max(np.linalg.norm(ps[:, 1:] - g, axis=1) / scale))
            ok = ok and row["rho_max_rel_diff_pysph"] < 1e-10 and row["field_max_rel_diff_pysph"] < 1e-8
        if k in vtk_names:
            vtk_csv = os.path.join(tmp, f"vtk_{k}.csv")
            last_json([py, os.path.join(HERE, "vtk_density.py"), "--particles", parts, "--h", repr(h), "--repeat", "1",
                       "--kernel", k, "--out", vtk_csv])
            vt = np.loadtxt(vtk_csv, skiprows=1)
            row["rho_max_rel_diff_vtk"] = float(np.max(np.abs(vt / ours["rho"] - 1)))
            ok = ok and row["rho_max_rel_diff_vtk"] < 1e-10
        rows.append(row)
        print(f"{k}: h = {h:.4g}, {row['mean_neighbours']:.0f} neighbours; " +
              "; ".join(f"{key} {val:.1e}" for key, val in row.items() if key.endswith("diff_pysph") or key.endswith("diff_vtk")))
    print(json.dumps({"workload": "peer-kernels", "agree": ok, "n": a.N, "results": rows}))
    return 0 if ok else 1


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sphx", default=os.path.join(ROOT, "build", "release", "app", "cli", "sphx"))
    ap.add_argument("--N", type=int, default=10000)
    ap.add_argument("--rc", type=float, default=0.25)
    ap.add_argument("--gamma", type=float, default=5.0 / 3.0)
    ap.add_argument("--h", default="0.05,0.15")
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--eta", type=float, default=1.2)
    ap.add_argument("--big", type=int, default=1000000, help="N of the usual-SPH and cKDTree comparison")
    ap.add_argument("--skip-big", action="store_true", help="leave out the runs at N = --big")
    ap.add_argument("--kernels-only", action="store_true",
                    help="only check every kernel's rho and grad P/rho against PySPH and VTK (issue 14)")
    a = ap.parse_args()
    py = "/usr/bin/python3"
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        parts = os.path.join(tmp, "particles.csv")
        subprocess.run([a.sphx, "sample", "--N", str(a.N), "--rc", str(a.rc), "--seed", str(a.seed), "--out", parts],
                       check=True, capture_output=True)
        if a.kernels_only:
            return compare_kernels(a, py, tmp, parts)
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
        # The eta rule: sphx's h (the iterated density, tree included) and whole field against PySPH's
        # Newton-Raphson summation density, started from one h for all (PySPH iterates to htol = 1e-10).
        eta_ours = last_json([a.sphx, "bench", "eta", "--particles", parts, "--gamma", repr(a.gamma), "--eta", repr(a.eta),
                              "--repeat", str(a.repeat)])
        eta_csv = os.path.join(tmp, "eta_pysph.csv")
        eta_peer = last_json([py, os.path.join(HERE, "pysph_eta.py"), "--particles", parts, "--eta", repr(a.eta),
                              "--repeat", str(max(1, a.repeat // 3)), "--out", eta_csv])
        ours_eta_csv = os.path.join(tmp, "ours_eta.csv")
        subprocess.run([a.sphx, "field", "--particles", parts, "--rc", str(a.rc), "--gamma", repr(a.gamma), "--eta",
                        repr(a.eta), "--out", ours_eta_csv], check=True, capture_output=True)
        ours_eta = np.genfromtxt(ours_eta_csv, delimiter=",", names=True)
        peer_eta = np.loadtxt(eta_csv, delimiter=",", skiprows=1)
        eta_row = {
            "eta": a.eta,
            "mean_neighbours": eta_ours["mean_neighbours"],
            "sphx_h_median_s": eta_ours["h_median_s"],
            "sphx_field_median_s": eta_ours["median_s"],
            "pysph_density_median_s": eta_peer["median_s"],
            "pysph_over_sphx_h": eta_peer["median_s"] / eta_ours["h_median_s"],
            "h_max_rel_diff_pysph": float(np.max(np.abs(peer_eta[:, 0] / ours_eta["h"] - 1))),
        }
        print(f"eta rule ({a.eta}, {eta_row['mean_neighbours']:.1f} neighbours): sphx h {eta_row['sphx_h_median_s'] * 1e3:.2f} ms "
              f"(whole field {eta_row['sphx_field_median_s'] * 1e3:.2f} ms), PySPH iterated density "
              f"{eta_row['pysph_density_median_s'] * 1e3:.1f} ms ({eta_row['pysph_over_sphx_h']:.1f}x); h agrees to "
              f"{eta_row['h_max_rel_diff_pysph']:.1e} (PySPH's htol 1e-10)")
        engine = {}
        # A run at 8 neighbours takes about 3 ms: its median over 9 runs is mostly when the shared machine
        # lets the second thread run, so these two take the median of at least 101.
        usual3k = {c: last_json([a.sphx, "bench", "usual", "--N", "3000", "--neighbours", str(c), "--repeat",
                                 str(max(a.repeat, 101))])
                   for c in (8, 600)}
        per_term = {c: usual3k[c]["median_s"] / (3000 * c) for c in usual3k}
        engine["n3000_ns_per_pair_term"] = {str(c): per_term[c] * 1e9 for c in per_term}
        engine["n3000_ratio_8_over_600"] = per_term[8] / per_term[600]
        print(f"usual SPH at N = 3000: {per_term[8] * 1e9:.1f} ns per pair term with 8 neighbours, "
              f"{per_term[600] * 1e9:.1f} ns with 600: ratio {engine['n3000_ratio_8_over_600']:.2f} (target <= 3)")
        sizes = [1000, 10000, 100000] + ([] if a.skip_big else [a.big])
        scaling = {n: last_json([a.sphx, "bench", "usual", "--N", str(n), "--neighbours", "64", "--repeat",
                                 str(a.repeat if n <= 100000 else max(1, a.repeat // 3))]) for n in sizes}
        per_particle = {n: scaling[n]["median_s"] / n for n in sizes}
        engine["usual64_s"] = {str(n): scaling[n]["median_s"] for n in sizes}
        engine["usual64_per_particle_spread"] = max(per_particle.values()) / min(per_particle.values())
        print("usual SPH, 64 neighbours: " + ", ".join(f"N = {n}: {scaling[n]['median_s'] * 1e3:.1f} ms "
                                                        f"({per_particle[n] * 1e9:.0f} ns per particle)" for n in sizes) +
              f"; per-particle cost spread {engine['usual64_per_particle_spread']:.2f}x (target <= 2)")
        if not a.skip_big:
            big = os.path.join(tmp, "big.csv")
            subprocess.run([a.sphx, "sample", "--N", str(a.big), "--rc", str(a.rc), "--seed", str(a.seed), "--out", big],
                           check=True, capture_output=True)
            kd = last_json([py, os.path.join(HERE, "ckdtree_knn.py"), "--particles", big, "--k", "66",
                            "--repeat", str(max(1, a.repeat // 3))])
            engine["ckdtree_k66_query_s"] = kd["median_s"]
            engine["ckdtree_over_usual"] = kd["median_s"] / scaling[a.big]["median_s"]
            print(f"usual SPH at N = {a.big} (tree, search, density and force): {scaling[a.big]['median_s']:.2f} s; "
                  f"cKDTree k = 66 query alone ({kd['workers']} workers): {kd['median_s']:.2f} s "
                  f"({engine['ckdtree_over_usual']:.1f}x, target >= 6)")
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
    print(json.dumps({"workload": "peers", "agree": True, "n": a.N, "results": results, "sweep": sweep_row,
                      "eta": eta_row, "engine": engine}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
