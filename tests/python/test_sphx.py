"""The Python module against the command line (same bytes), a NumPy brute-force oracle, analytic
scalings, its errors, its copies, the GIL and interrupts. Run by ctest (python.pytest) with
PYTHONPATH at the built package and SPHX_CLI at the built sphx."""

import os
import signal
import subprocess
import threading
import time
import tracemalloc

import numpy as np
import pytest

import sphx

CLI = os.environ.get("SPHX_CLI", "sphx")
RC = 0.25
GAMMA = 5.0 / 3.0


def run_cli(*args):
    subprocess.run([CLI, *map(str, args), "--quiet"] if args[0] != "sample" else [CLI, *map(str, args)],
                   check=True, stdout=subprocess.DEVNULL)


def fmt(v):
    """scenes::formatNumber: 17 significant digits, "nan"."""
    v = float(v)
    return "nan" if np.isnan(v) else "%.17g" % v


def read_xyz(path):
    return np.loadtxt(path, delimiter=",", skiprows=1, usecols=(0, 1, 2))


@pytest.fixture(scope="module")
def particles(tmp_path_factory):
    """3000 particles written by `sphx sample` and read back (17 digits round-trip exactly)."""
    d = tmp_path_factory.mktemp("p")
    path = d / "p.csv"
    run_cli("sample", "--N", 3000, "--rc", RC, "--seed", 7, "--out", path)
    return path, read_xyz(path)


# ---- the same numbers as the command line --------------------------------------------------------------


def test_sample_is_the_cli_sample(particles):
    path, x = particles
    s = sphx.sample(3000, RC, seed=7)
    assert s.shape == (3000, 3) and s.dtype == np.float64 and s.flags.c_contiguous
    assert np.array_equal(s, x)  # bit for bit


def field_csv(particles, f):
    x = f["x"]
    e = f["exact"]
    g = f["grad"]
    lines = ["id,x,y,z,r,h,n_ngb,rho,rho_exact,gx,gy,gz,ex,ey,ez,E_r,E_mod,E_dir,cos_theta,flags"]
    for k in range(len(f["id"])):
        cells = [str(f["id"][k])] + [fmt(v) for v in (x[k, 0], x[k, 1], x[k, 2], f["r"][k], f["h"][k])]
        cells.append(str(f["n_ngb"][k]))
        cells += [fmt(v) for v in (f["rho"][k], f["rho_exact"][k], g[k, 0], g[k, 1], g[k, 2], e[k, 0], e[k, 1], e[k, 2],
                                   f["E_r"][k], f["E_mod"][k], f["E_dir"][k], f["cos_theta"][k])]
        cells.append(sphx.flag_names(f["flags"][k]))
        lines.append(",".join(cells))
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("rule,cli_rule,probes", [
    ({"neighbours": 40}, ["--neighbours", 40], None),        # the whole-field engine
    ({"h": 0.05}, ["--h", 0.05], None),
    ({"eta": 1.2}, ["--eta", 1.2], None),
    ({"h": 0.08}, ["--h", 0.08], [0, 17, 2999, 5, 5]),       # the probe path, repeats and order kept
])
def test_field_gives_the_cli_bytes(particles, tmp_path, rule, cli_rule, probes):
    path, x = particles
    out = tmp_path / "f.csv"
    extra = ["--probes", ",".join(map(str, probes))] if probes else []
    run_cli("field", "--particles", path, "--rc", RC, "--gamma", "5/3", *cli_rule, *extra, "--out", out)
    f = sphx.field(x, RC, GAMMA, probes=probes, **rule)
    assert field_csv(particles, f) == out.read_text()


@pytest.mark.parametrize("kernel", sphx.KERNELS)
def test_field_gives_the_cli_bytes_for_every_kernel(particles, tmp_path, kernel):
    path, x = particles
    out = tmp_path / "f.csv"
    run_cli("field", "--particles", path, "--rc", RC, "--gamma", "5/3", "--neighbours", 30, "--kernel", kernel,
            "--out", out)
    f = sphx.field(x, RC, GAMMA, neighbours=30, kernel=kernel)
    assert field_csv(particles, f) == out.read_text()
    assert (f["n_ngb"] == 30).all()


def sweep_csvs(s):
    c = s["curves"]
    curves = ["id,shell,h,n_ngb,E_r,E_mod,E_dir,cos_theta,flags"]
    for k in range(len(c["id"])):
        curves.append(",".join([str(c["id"][k]), str(c["shell"][k]), fmt(c["h"][k]), str(c["n_ngb"][k])] +
                               [fmt(c[n][k]) for n in ("E_r", "E_mod", "E_dir", "cos_theta")] +
                               [sphx.flag_names(c["flags"][k])]))
    o = s["optima"]
    optima = [",".join(o.keys())]
    for q in range(len(o["id"])):
        cells = []
        for name, col in o.items():
            v = col[q]
            if name.startswith("flags_"):
                cells.append(sphx.flag_names(v, optimum=True))
            elif isinstance(v, str):
                cells.append(v)
            elif np.issubdtype(col.dtype, np.integer):
                cells.append(str(v))
            else:
                cells.append(fmt(v))
        optima.append(",".join(cells))
    x = s["crossings"]
    cross = ["id,h,n_ngb,E_r,E_dir"] + [
        ",".join([str(x["id"][k]), fmt(x["h"][k]), str(x["n_ngb"][k]), fmt(x["E_r"][k]), fmt(x["E_dir"][k])])
        for k in range(len(x["id"]))]
    return ["\n".join(t) + "\n" for t in (curves, optima, cross)]


@pytest.mark.parametrize("opts,cli_opts", [
    ({"per_shell": 6, "h_values": 80}, ["--probes-per-shell", 6, "--h-values", 80]),
    ({"probes": [3, 99, 1500], "nn_window": "1:20", "emod_choice": "lowest-er"},
     ["--probes", "3,99,1500", "--nn-window", "1:20", "--emod-choice", "lowest-er"]),
])
def test_sweep_gives_the_cli_bytes(particles, tmp_path, opts, cli_opts):
    path, x = particles
    outs = [tmp_path / n for n in ("c.csv", "o.csv", "x.csv")]
    run_cli("sweep", "--particles", path, "--rc", RC, "--gamma", "5/3", *cli_opts, "--out", outs[0],
            "--optima", outs[1], "--crossings", outs[2])
    s = sphx.sweep(x, RC, GAMMA, **opts)
    for mine, theirs in zip(sweep_csvs(s), outs):
        assert mine == theirs.read_text(), theirs.name


@pytest.mark.parametrize("kernel", sphx.KERNELS)
def test_sweep_gives_the_cli_bytes_for_every_kernel(particles, tmp_path, kernel):
    path, x = particles
    outs = [tmp_path / n for n in ("c.csv", "o.csv", "x.csv")]
    run_cli("sweep", "--particles", path, "--rc", RC, "--gamma", "5/3", "--probes-per-shell", 3, "--h-values", 40,
            "--kernel", kernel, "--out", outs[0], "--optima", outs[1], "--crossings", outs[2])
    s = sphx.sweep(x, RC, GAMMA, per_shell=3, h_values=40, kernel=kernel)
    assert list(s["optima"]["kernel"]) == [kernel] * 9
    for mine, theirs in zip(sweep_csvs(s), outs):
        assert mine == theirs.read_text(), theirs.name


def test_study_kernel_redoes_the_densities_but_not_the_sample():
    """A new kernel keeps the sample and the probes; each probe's N_n at its optimum counts the others within
    the kernel's support (M6: 3h), counted here in NumPy; back at M4 the numbers are M4's again."""
    x = sphx.sample(2000, RC, seed=21)
    st = sphx.Study(x, rc=RC, gamma=GAMMA, per_shell=4, h_values=60)
    o4 = st.optima()
    before = st.counts()
    st.set(kernel="m6")
    assert st.params["kernel"] == "m6"
    o6 = st.optima()
    c = st.counts()
    for stage in ("particles", "probes", "neighbourhoods"):
        assert c[stage] == before[stage], stage
    assert c["densities"] == before["densities"] + 1
    assert not np.array_equal(o6["h_Er"], o4["h_Er"], equal_nan=True)
    for q, i in enumerate(o6["id"]):
        d = np.linalg.norm(x - x[i], axis=1)
        assert o6["n_ngb_Er"][q] == np.count_nonzero(d < 3.0 * o6["h_Er"][q]) - 1, q
    st.set(kernel="m4")
    again = st.optima()
    for k in o4:
        assert np.array_equal(again[k], o4[k], equal_nan=again[k].dtype.kind == "f"), k


# ---- an oracle that shares no code with the core ---------------------------------------------------------


def cubic_spline(r, h):
    """eq. (2): W and dW/dr, 3-D normalisation 1/(pi h^3)."""
    v = r / h
    n3 = 1.0 / (np.pi * h ** 3)
    w = np.where(v < 1, 1 - 1.5 * v ** 2 + 0.75 * v ** 3, np.where(v < 2, 0.25 * (2 - v) ** 3, 0.0)) * n3
    dw = np.where(v < 1, -3 * v + 2.25 * v ** 2, np.where(v < 2, -0.75 * (2 - v) ** 2, 0.0)) * n3 / h
    return w, dw


def test_field_matches_a_numpy_brute_force_oracle():
    rng = np.random.default_rng(3)
    x = rng.normal(scale=0.3, size=(400, 3))
    m = rng.uniform(0.5, 1.5, size=400) / 400
    h = 0.12
    d = x[:, None, :] - x[None, :, :]
    r = np.linalg.norm(d, axis=2)
    w, dw = cubic_spline(r, h)
    rho = (w * m[None, :]).sum(axis=1)                  # eq. (4), self term included
    A = rho ** (GAMMA - 2.0)                            # P/rho^2, K = 1
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = np.where(r[..., None] > 0, d / r[..., None], 0.0)
    terms = (m[None, :] * (A[:, None] + A[None, :]) * dw)[..., None] * unit  # eq. (3)
    grad = terms.sum(axis=1)
    scale = np.abs(terms).sum(axis=1).max(axis=1)
    for probes in (None, [7, 0, 399]):
        f = sphx.field(x, RC, GAMMA, h=h, masses=m, probes=probes)
        ids = np.arange(400) if probes is None else np.array(probes)
        assert np.array_equal(f["id"], ids)
        assert np.allclose(f["rho"], rho[ids], rtol=1e-13, atol=0)
        assert np.all(np.abs(f["grad"] - grad[ids]) <= 1e-12 * scale[ids, None])


def test_mass_scaling_is_exact():
    """Doubling every mass doubles rho and multiplies grad P/rho by 2^(gamma-1) (eqs. (3), (4))."""
    x = sphx.sample(2000, RC, seed=2)
    m = np.full(2000, 1.0 / 2000)
    a = sphx.field(x, RC, GAMMA, neighbours=50, masses=m)
    b = sphx.field(x, RC, GAMMA, neighbours=50, masses=2 * m)
    assert np.allclose(b["rho"], 2 * a["rho"], rtol=1e-14, atol=0)
    assert np.allclose(b["grad"], 2 ** (GAMMA - 1) * a["grad"], rtol=1e-12, atol=0)
    c = sphx.field(x, RC, GAMMA, neighbours=50)  # the default: mass / n each
    assert np.array_equal(c["grad"], a["grad"])


# ---- a user's own exact field -------------------------------------------------------------------------


def plummer_exact(x, gamma, K=1.0, rc=RC, mass=1.0):
    """grad P / rho = K gamma rho^(gamma-2) grad rho of eq. (12), written here in NumPy."""
    r2 = (x ** 2).sum(axis=1)
    rho0 = 3.0 * mass / (4 * np.pi * rc ** 3)
    rho = rho0 * (1 + r2 / rc ** 2) ** -2.5
    grad_rho = (-5 * rho / (rc ** 2 + r2))[:, None] * x
    return (K * gamma * rho ** (gamma - 2))[:, None] * grad_rho


def test_exact_callback_measures_against_any_profile():
    x = sphx.sample(3000, RC, seed=4)
    plain = sphx.field(x, RC, GAMMA, neighbours=60)
    mine = sphx.field(x, RC, GAMMA, neighbours=60, exact=plummer_exact)
    assert "rho_exact" not in mine
    assert np.allclose(mine["exact"], plain["exact"], rtol=1e-12, atol=0)
    assert np.allclose(mine["E_r"], plain["E_r"], rtol=1e-9, atol=0)
    # Twice the field: E_dir is unchanged, E_r and E_mod follow from their definitions, eqs. (9)-(11).
    twice = sphx.field(x, RC, GAMMA, neighbours=60, exact=lambda p, g, k: 2 * plummer_exact(p, g, k))
    e, a = twice["exact"], twice["grad"]
    ne = np.linalg.norm(e, axis=1)
    assert np.allclose(twice["E_r"], np.linalg.norm(e - a, axis=1) / ne, rtol=1e-12)
    assert np.allclose(twice["E_mod"], np.abs(ne - np.linalg.norm(a, axis=1)) / ne, rtol=1e-12)
    assert np.allclose(twice["E_dir"], plain["E_dir"], rtol=1e-12, atol=1e-15)


def test_study_exact_callback_gets_gamma_and_reruns_the_curves():
    x = sphx.sample(2000, RC, seed=5)
    seen = []

    def exact(p, gamma, K):
        seen.append((gamma, K))
        return plummer_exact(p, gamma, K)

    st = sphx.Study(x, rc=RC, gamma=GAMMA, per_shell=5, h_values=60, exact=exact)
    ref = sphx.Study(x, rc=RC, gamma=GAMMA, per_shell=5, h_values=60)
    assert np.allclose(st.optima()["h_Er"], ref.optima()["h_Er"], rtol=1e-6)
    st.set(gamma=2.0, K=3.0)
    ref.set(gamma=2.0, K=3.0)
    assert np.allclose(st.optima()["h_Er"], ref.optima()["h_Er"], rtol=1e-6)
    assert seen == [(GAMMA, 1.0), (2.0, 3.0)]


# ---- stages, copies and the GIL -----------------------------------------------------------------------


def test_study_reruns_only_what_gamma_needs():
    x = sphx.sample(3000, RC, seed=6)
    st = sphx.Study(x, rc=RC, gamma=GAMMA, per_shell=5, h_values=60)
    st.optima()
    before = st.counts()
    st.set(gamma=1.4)
    after_opt = st.optima()
    c = st.counts()
    for stage in ("particles", "probes", "grid", "geometry", "densities"):
        assert c[stage] == before[stage], stage
    for stage in ("pressure", "curves", "optima"):
        assert c[stage] == before[stage] + 1, stage
    fresh = sphx.Study(x, rc=RC, gamma=1.4, per_shell=5, h_values=60).optima()
    for k in after_opt:
        assert np.array_equal(after_opt[k], fresh[k]), k


def test_study_mass_and_K_are_rescalings_that_rerun_nothing():
    """grad P / rho scales by K M^(gamma-1) (eqs. (3), (4), (12)); the errors and every h stay."""
    gamma, M, K = 1.4, 3.7, 0.42
    x = sphx.sample(2000, RC, seed=18)
    st = sphx.Study(x, rc=RC, gamma=gamma, per_shell=4, h_values=60)
    c0, o0, dk0 = st.curves(), st.optima(), st.double_kernel()
    before = st.counts()
    st.set(mass=M, K=K)
    c, o, dk = st.curves(), st.optima(), st.double_kernel()
    assert st.counts() == before
    f = K * M ** (gamma - 1)
    assert np.allclose(c["grad"], f * c0["grad"], rtol=1e-15, atol=0)
    for key in ("h", "n_ngb", "E_r", "E_mod", "E_dir", "cos_theta", "flags"):
        assert np.array_equal(c[key], c0[key], equal_nan=c[key].dtype.kind == "f"), key
    for key in o:
        assert np.array_equal(o[key], o0[key], equal_nan=o[key].dtype.kind == "f"), key
    assert np.array_equal(dk["h_mod"], dk0["h_mod"]) and np.array_equal(dk["E_r"], dk0["E_r"], equal_nan=True)
    # Against computations at M and K themselves: the exact field in NumPy, eq. (3) by sphx.field with
    # masses M/n (neighbour lists instead of the sweep's tables).
    ids, grid = st.probes()["id"], st.grid()
    assert np.allclose(dk["exact"], plummer_exact(x[ids], gamma, K, mass=M), rtol=1e-12, atol=0)
    for p in (0, 5, 9):
        for k in (20, 45):
            a = st.field_at(p, grid[k])
            b = sphx.field(x, RC, gamma, h=grid[k], probes=[ids[p]], mass=M, K=K)["grad"][0]
            assert np.allclose(a, b, rtol=1e-10, atol=1e-12 * np.linalg.norm(b)), (p, k)


def test_c_contiguous_float64_is_not_copied():
    x = sphx.sample(200000, RC, seed=8)
    st = sphx.Study(x, rc=RC)
    assert np.shares_memory(st.positions, x)
    assert not st.positions.flags.writeable
    # NumPy's allocations are traced: a converted copy of the input would be one of them.
    for arr, copied in ((x, False), (np.asfortranarray(x), True), (x.astype(np.float32), True)):
        tracemalloc.start()
        sphx.field(arr, RC, GAMMA, h=0.02, probes=[0, 1, 2])
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        assert (peak >= x.nbytes) == copied, (arr.dtype, arr.flags.c_contiguous, peak)
    other = sphx.Study(x.astype(np.float32), rc=RC)
    assert not np.shares_memory(other.positions, x)


def test_results_do_not_depend_on_the_input_layout():
    x = sphx.sample(2000, RC, seed=9)
    a = sphx.field(x, RC, GAMMA, neighbours=30)
    b = sphx.field(np.asfortranarray(x), RC, GAMMA, neighbours=30)
    c = sphx.field(x.tolist(), RC, GAMMA, neighbours=30)
    for k in ("rho", "grad", "E_r"):
        assert np.array_equal(a[k], b[k]) and np.array_equal(a[k], c[k])


def test_computation_releases_the_gil():
    x = sphx.sample(30000, RC, seed=10)
    done = threading.Event()
    elapsed = []

    def work():
        t = time.perf_counter()
        sphx.sweep(x, RC, GAMMA, per_shell=30)
        elapsed.append(time.perf_counter() - t)
        done.set()

    t = threading.Thread(target=work)
    t.start()
    ticks = 0
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    t.join()
    # Holding the GIL, the sweep would let this loop run only when it ends.
    assert ticks >= 0.3 * elapsed[0] / 0.001 * 0.5, (ticks, elapsed)


def test_interrupt_stops_a_long_sweep():
    x = sphx.sample(100000, RC, seed=11)
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    t = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        sphx.sweep(x, RC, GAMMA)  # about 10 s on two cores
    timer.cancel()
    assert time.perf_counter() - t < 4.0


def test_progress_callback_hears_stages_and_can_stop():
    x = sphx.sample(5000, RC, seed=12)
    heard = []
    sphx.sweep(x, RC, GAMMA, per_shell=5, progress=lambda s, f: heard.append((s, f)))
    stages = {s for s, _ in heard}
    assert {"densities", "curves"} <= stages or {"density", "curves"} <= stages, stages
    assert all(0.0 <= f <= 1.0 for _, f in heard)

    class Stop(Exception):
        pass

    def stop(stage, fraction):
        raise Stop(stage)

    with pytest.raises(Stop):
        sphx.sweep(x, RC, GAMMA, per_shell=5, progress=stop)


# ---- bad input ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("call,error,words", [
    (lambda x: sphx.field(x[:, :2], RC, GAMMA, h=0.1), ValueError, "(n, 3)"),
    (lambda x: sphx.field(x, RC, GAMMA), ValueError, "exactly one of h, neighbours or eta"),
    (lambda x: sphx.field(x, RC, GAMMA, h=0.1, neighbours=3), ValueError, "exactly one"),
    (lambda x: sphx.field(x, RC, GAMMA, h=-1), ValueError, "h must be"),
    (lambda x: sphx.field(x, -1, GAMMA, h=0.1), ValueError, "r_c"),
    (lambda x: sphx.field(x, RC, GAMMA, neighbours=5000), ValueError, "neighbour count"),
    (lambda x: sphx.field(x, RC, GAMMA, eta=0.5), ValueError, "eta"),
    (lambda x: sphx.field(x, RC, GAMMA, h=0.1, probes=[0, 1000]), ValueError, "probe 1000"),
    (lambda x: sphx.field(x, RC, GAMMA, h=0.1, kernel="gauss"), ValueError,
     "the kernels are: m4, m5, m6, wendland-c2, wendland-c4, wendland-c6"),
    (lambda x: sphx.sweep(x, RC, GAMMA, kernel="gauss"), ValueError,
     "the kernels are: m4, m5, m6, wendland-c2, wendland-c4, wendland-c6"),
    (lambda x: sphx.Study(x, kernel="M4"), ValueError, "unknown kernel 'M4'"),
    (lambda x: sphx.field(np.where(x > 0.3, np.nan, x), RC, GAMMA, h=0.1), ValueError, "finite"),
    (lambda x: sphx.field(x, RC, GAMMA, h=0.1, exact=lambda p, g, k: p[:, :2]), ValueError, "(m, 3)"),
    (lambda x: sphx.field(x, RC, GAMMA, h=0.1, exact=lambda p, g, k: 1 / 0), ZeroDivisionError, "division"),
    (lambda x: sphx.field(x, RC, GAMMA, h=0.1, exact=lambda p, g, k: np.full_like(p, np.inf)), ValueError, "finite"),
    (lambda x: sphx.field(x, RC, GAMMA, h=0.1, probes=[1.9, 2.5]), ValueError, "whole particle indices"),
    (lambda x: sphx.field(x, RC, GAMMA, h=0.1, probes=[True, False]), ValueError, "whole particle indices"),
    (lambda x: sphx.field(x, RC, GAMMA, h=0.1, probes=[-1]), ValueError, "probe -1"),
    (lambda x: sphx.field(x, RC, GAMMA, neighbours=2.5), ValueError, "whole number"),
    (lambda x: sphx.field(x, RC, GAMMA, h=0.1, truncation=-1), ValueError, "truncation"),
    (lambda x: sphx.sweep(x, RC, GAMMA, probes=[-1]), ValueError, "probe -1"),
    (lambda x: sphx.sweep(x, RC, GAMMA, probes=[1.7]), ValueError, "whole particle indices"),
    (lambda x: sphx.sweep(x, RC, GAMMA, per_shell=-1), ValueError, "per_shell"),
    (lambda x: sphx.sweep(x, RC, GAMMA, h_values=2.5), ValueError, "h_values"),
    (lambda x: sphx.Study(x, modulus=("neighbours", -3)), ValueError, "modulus neighbour count"),
    (lambda x: sphx.Study(x, probes=[1, 2], per_shell=4), TypeError, "not both"),
    (lambda x: sphx.Study(x, n=50), ValueError, "positions given"),
    (lambda x: sphx.field(x, RC, GAMMA, h=0.1, masses=np.ones(5)), ValueError, "masses"),
    (lambda x: sphx.field("not numbers", RC, GAMMA, h=0.1), (TypeError, ValueError), ""),
    (lambda x: sphx.sweep(x, RC, GAMMA, per_shell=2000), ValueError, "per shell"),
    (lambda x: sphx.sweep(x, RC, GAMMA, nn_window="30:10"), ValueError, "window"),
    (lambda x: sphx.sweep(x, RC, GAMMA, emod_choice="best"), ValueError, "nearest-er"),
    (lambda x: sphx.sweep(x, RC, GAMMA, memory_limit="1M"), sphx.MemoryRefused, "needs about"),
    (lambda x: sphx.Study(x, gama=2), TypeError, "unknown parameter 'gama'"),
])
def test_bad_input_raises_with_a_clear_message(call, error, words):
    x = sphx.sample(1000, RC, seed=13)
    with pytest.raises(error) as e:
        call(x)
    assert words in str(e.value)


def test_memory_refused_is_a_memory_error_and_allocates_nothing():
    x = sphx.sample(20000, RC, seed=14)
    st = sphx.Study(x, rc=RC, memory_limit=10_000_000)
    with pytest.raises(MemoryError):
        st.optima()
    assert st.counts()["geometry"] == 0
    st.set(memory_limit=None)
    assert len(st.optima()["id"]) == 90


def test_the_readme_example_runs(tmp_path, monkeypatch):
    """README "Python": the notebook cell, as written there."""
    pytest.importorskip("matplotlib")
    readme = open(os.path.join(os.path.dirname(__file__), "..", "..", "README.md"), encoding="utf-8").read()
    section = readme.split("\n## Python\n", 1)[1]
    code = section.split("```python\n", 1)[1].split("```", 1)[0]
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    import matplotlib
    matplotlib.use("Agg")
    exec(compile(code, "README.md", "exec"), {})
    assert (tmp_path / "er_vs_h.png").stat().st_size > 10000


def test_field_at_and_double_kernel_agree_with_field():
    """The sweep shares one h among all particles: at a grid value its eq. (3) is sphx.field's with that h
    (through another code path: neighbour lists instead of the sorted table)."""
    x = sphx.sample(3000, RC, seed=15)
    st = sphx.Study(x, rc=RC, gamma=GAMMA, per_shell=4, h_values=60, ratio=2.0)
    ids = st.probes()["id"]
    grid = st.grid()
    for p in (0, 5, 9):
        for k in (20, 45):
            a = st.field_at(p, grid[k])
            b = sphx.field(x, RC, GAMMA, h=grid[k], probes=[ids[p]])["grad"][0]
            assert np.allclose(a, b, rtol=1e-10, atol=1e-12 * np.linalg.norm(b)), (p, k)
    dk = st.double_kernel()
    for p in (0, 5, 9):
        mod = sphx.field(x, RC, GAMMA, h=dk["h_mod"][p], probes=[ids[p]])["grad"][0]
        dirn = sphx.field(x, RC, GAMMA, h=dk["h_dir"][p], probes=[ids[p]])["grad"][0]
        assert dk["h_dir"][p] == 2.0 * dk["h_mod"][p]
        expected = np.linalg.norm(mod) * dirn / np.linalg.norm(dirn)
        # Off the grid P/rho^2 is Hermite-interpolated: within 1e-6 (the core's bound, relative to sum |terms|).
        assert np.linalg.norm(dk["grad"][p] - expected) <= 1e-6 * np.linalg.norm(expected), p


def test_masses_set_the_exact_fields_mass():
    x = sphx.sample(2000, RC, seed=16)
    m = np.full(2000, 2.0 / 2000)
    a = sphx.field(x, RC, GAMMA, neighbours=40, masses=m)
    b = sphx.field(x, RC, GAMMA, neighbours=40, mass=2.0)
    assert np.allclose(a["exact"], b["exact"], rtol=1e-13, atol=0) and np.allclose(a["E_r"], b["E_r"], rtol=1e-12)


def test_a_failed_set_changes_nothing():
    st = sphx.Study(sphx.sample(1000, RC, seed=17), rc=RC, gamma=GAMMA)
    with pytest.raises(TypeError):
        st.set(gamma=2.0, exact=5)
    assert st.params["gamma"] == GAMMA


def test_one_study_computes_in_one_thread_at_a_time():
    x = sphx.sample(20000, RC, seed=18)
    st = sphx.Study(x, rc=RC, gamma=GAMMA)
    errors, results = [], []

    def work():
        try:
            results.append(st.optima()["h_Er"])
        except RuntimeError as e:
            errors.append(str(e))

    threads = [threading.Thread(target=work) for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(results) >= 1 and len(results) + len(errors) == 3
    assert all("one Study per thread" in e for e in errors)
    fresh = sphx.Study(x, rc=RC, gamma=GAMMA).optima()["h_Er"]
    assert all(np.array_equal(r, fresh) for r in results)


def test_a_callback_cannot_use_its_own_study():
    st = sphx.Study(sphx.sample(5000, RC, seed=19), rc=RC, gamma=GAMMA, per_shell=5)
    st.set(progress=lambda stage, f: st.cost())
    with pytest.raises(RuntimeError, match="its own callbacks"):
        st.optima()
    st.set(progress=None)
    assert len(st.optima()["id"]) == 15
