#!/usr/bin/python3
"""VTK peer: vtkSPHInterpolator (VTK 9.1, cubic spline kernel, support 2h) evaluates the SPH density,
eq. (4), at every particle of a CSV: interpolating f = 1 with unit density weights gives sum_j m_j W.

Run with Debian's /usr/bin/python3 (python3-vtk9). Prints one JSON line; with --out writes rho.
"""
import argparse
import json
import statistics
import time

import numpy as np
import vtk
from vtk.util import numpy_support


# VTK 9.1's SPH kernels with the support and 3-D normalisation of sphx's (kernel.hpp).
KERNELS = {"m4": "vtkSPHCubicKernel", "m5": "vtkSPHQuarticKernel", "m6": "vtkSPHQuinticKernel",
           "wendland-c2": "vtkWendlandQuinticKernel"}


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--particles", required=True)
    ap.add_argument("--h", type=float, required=True)
    ap.add_argument("--mass", type=float, default=1.0)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--out")
    ap.add_argument("--kernel", default="m4", choices=sorted(KERNELS),
                    help="sphx's kernel name: m4 vtkSPHCubicKernel, m5 vtkSPHQuarticKernel, m6 vtkSPHQuinticKernel, "
                         "wendland-c2 vtkWendlandQuinticKernel")
    a = ap.parse_args()

    xyz = np.ascontiguousarray(np.loadtxt(a.particles, delimiter=",", skiprows=1, usecols=(0, 1, 2)))
    n = len(xyz)
    points = vtk.vtkPoints()
    points.SetData(numpy_support.numpy_to_vtk(xyz, deep=True))
    source = vtk.vtkPolyData()
    source.SetPoints(points)
    for name, values in (("m", np.full(n, a.mass / n)), ("one", np.ones(n))):
        arr = numpy_support.numpy_to_vtk(values, deep=True)
        arr.SetName(name)
        source.GetPointData().AddArray(arr)
    probes = vtk.vtkPolyData()
    probes.SetPoints(points)

    kernel = getattr(vtk, KERNELS[a.kernel])()
    kernel.SetDimension(3)
    kernel.SetSpatialStep(a.h)
    locator = vtk.vtkStaticPointLocator()
    interp = vtk.vtkSPHInterpolator()
    interp.SetInputData(probes)
    interp.SetSourceData(source)
    interp.SetKernel(kernel)
    interp.SetLocator(locator)
    interp.SetMassArrayName("m")
    interp.SetDensityArrayName("one")
    interp.SetShepardNormalization(False)
    interp.SetPassPointArrays(False)
    times = []
    for _ in range(a.repeat):
        interp.Modified()
        t = time.perf_counter()
        interp.Update()
        times.append(time.perf_counter() - t)
    rho = numpy_support.vtk_to_numpy(interp.GetOutput().GetPointData().GetArray("one"))
    if a.out:
        np.savetxt(a.out, rho, header="rho", comments="", fmt="%.17g")
    print(json.dumps({"peer": "vtk", "version": vtk.vtkVersion.GetVTKVersion(), "n": n, "h": a.h, "kernel": a.kernel,
                      "median_s": statistics.median(times), "min_s": min(times)}))


if __name__ == "__main__":
    main()
