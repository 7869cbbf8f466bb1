"""sphx: how well SPH approximates the pressure force, and how to choose h, on NumPy arrays.

The same core as the ``sphx`` command line and the ``sphx-gui`` explorer (Capuzzo-Dolcetta & Di Lisio's
study of the SPH estimate of grad P / rho, eq. (3), on a Plummer sphere with P = K rho^gamma):

    import sphx
    x = sphx.sample(10000, rc=0.25, seed=1)              # (n, 3) positions, eq. (13)
    f = sphx.field(x, rc=0.25, gamma=5/3, neighbours=64)  # rho, grad, exact, E_r, E_mod, E_dir, ...
    s = sphx.sweep(x, rc=0.25, gamma=5/3)                 # E_r(h) per probe and the optimal h
    st = sphx.Study(x, rc=0.25, gamma=5/3)                # cached stages: a new gamma reruns only
    st.set(gamma=2.0); st.optima()                        # the pressure table, the curves and optima

Positions are (n, 3) arrays, one particle per row. A C-contiguous float64 array is read where it lies
(no copy); anything else NumPy can turn into one is converted once. Every result is a dict of NumPy
arrays named like the command line's CSV columns, so ``pandas.DataFrame(result)`` is the CSV's table.
Computation releases the GIL; Ctrl-C (or a notebook's interrupt) stops a long stage and raises
KeyboardInterrupt. Bad input raises ValueError or TypeError with the command line's messages; a sweep
that cannot fit in memory raises sphx.MemoryRefused (a MemoryError) before it allocates.

A custom exact field: pass ``exact=f`` where ``f(x, gamma, K)`` returns the exact grad P / rho (m, 3)
at the points x (m, 3); E_r, E_mod and E_dir are then measured against it (any density profile, any
particles, not only a Plummer sample).

A Study computes in one thread at a time: use one Study per thread, and do not call a Study from its
own progress or exact callbacks (either raises RuntimeError rather than corrupting its stages).
"""

import numpy as _np

from . import _core

__version__ = _core.__version__
#: The instruction set of the whole-field kernels this machine runs (avx512, avx2 or sse2).
isa = _core.isa

Cancelled = _core.Cancelled
MemoryRefused = _core.MemoryRefused

#: The kernels sphx computes with: the paper's cubic spline M4 (eq. (2)), the quartic and quintic
#: B-splines M5 (support 2.5h) and M6 (3h), and the Wendland C2, C4 and C6 kernels (2h).
KERNELS = tuple(_core.kernel_names())
#: Those the sweep (sweep, Study) takes: every kernel since the sweep's stages take one.
SWEEP_KERNELS = KERNELS

__all__ = ["sample", "field", "sweep", "Study", "flag_names", "Cancelled", "MemoryRefused", "KERNELS", "SWEEP_KERNELS", "isa"]


def _check_kernel(kernel, known=KERNELS):
    if kernel not in known:
        if kernel in KERNELS:
            raise ValueError(f"the sweep takes only the kernels {', '.join(known)} so far, not {kernel!r}")
        raise ValueError(f"unknown kernel {kernel!r}; the kernels are: {', '.join(KERNELS)}")


def _indices(probes, what="probes"):
    """Particle indices as int64, refusing what is not a whole number >= 0 (no silent truncation)."""
    a = _np.asarray(probes)
    if a.ndim != 1:
        raise ValueError(f"{what} must be a 1-D sequence of particle indices")
    if a.size and (a.dtype == bool or not (_np.issubdtype(a.dtype, _np.integer) or
                                           (_np.issubdtype(a.dtype, _np.floating) and _np.all(a == _np.floor(a))))):
        raise ValueError(f"{what} must be whole particle indices, not {a.dtype} values like {a.ravel()[0]!r}")
    if a.size and a.min() < 0:
        raise ValueError(f"probe {int(a.min())} is not a particle index (they start at 0)")
    if a.size and a.max() >= 2 ** 32:
        raise ValueError(f"probe {int(a.max())} is not a particle index")
    return a.astype(_np.int64)


def _whole(name, value, minimum):
    if isinstance(value, bool) or not float(value).is_integer() or value < minimum:
        raise ValueError(f"{name} must be a whole number >= {minimum}, not {value!r}")
    return int(value)


def _progress(progress):
    if progress is not None and not callable(progress):
        raise TypeError("progress must be a callable progress(stage, fraction) or None")
    return progress


def flag_names(flags, optimum=False):
    """The names of error flags (or, with optimum=True, of optimum flags) as the CSVs write them.

    flags: one integer or an array of them; returns a str or a list of str ("ok", "exact_zero", ...).
    """
    name = _core.optimum_flag_names if optimum else _core.error_flag_names
    if _np.ndim(flags) == 0:
        return name(int(flags))
    return [name(int(f)) for f in _np.asarray(flags).ravel()]


def sample(n, rc, seed=1, mass=1.0, truncation=None):
    """n positions sampling the Plummer sphere of radius rc (eq. (13)), as an (n, 3) float64 array.

    The same seed gives the same bits as ``sphx sample`` on any machine. truncation: an optional
    truncation radius (the paper's sphere is untruncated); mass only sets the model's normalisation.
    """
    return _core.sample(int(n), float(rc), int(seed), float(mass), 0.0 if truncation is None else float(truncation))


def field(positions, rc, gamma, h=None, neighbours=None, eta=None, kernel="m4", probes=None, mass=None,
          masses=None, K=1.0, truncation=None, exact=None, progress=None):
    """The SPH grad P / rho of eq. (3) at particles, against the exact field, with eqs. (9)-(11).

    Give one of h (one kernel size for every particle), neighbours (each particle's h holds this many
    others within the kernel's support, 2h for m4: usual SPH) or eta (h = eta (m/rho)^(1/3), the rule of
    GADGET, SWIFT and Phantom). kernel: one of KERNELS.
    probes: the particle indices to evaluate (default: every particle, through the whole-field engine).
    masses: per-particle masses (default: mass / n each); mass: the Plummer sphere's total mass behind
    the exact field (default: the sum of masses, else 1). exact: f(x, gamma, K) -> (m, 3), the exact
    field to measure against (default: the Plummer sphere's).

    Returns a dict of arrays, one entry per probe: id, x (m, 3), r, h, n_ngb, rho, rho_exact (Plummer
    only), grad (m, 3, the SPH estimate), exact (m, 3), E_r, E_mod, E_dir, cos_theta, flags (see
    flag_names), and pairs (the pair interactions, an int). The columns of ``sphx field``.
    """
    _check_kernel(kernel)
    given = [(k, v) for k, v in (("h", h), ("neighbours", neighbours), ("eta", eta)) if v is not None]
    if len(given) != 1:
        raise ValueError("field: give exactly one of h, neighbours or eta")
    if exact is not None and not callable(exact):
        raise TypeError("exact must be a callable f(x, gamma, K) or None")
    if mass is None:
        mass = 1.0 if masses is None else float(_np.sum(masses))
    rule, value = given[0]
    if rule == "neighbours":
        value = _whole("neighbours", value, 1)
    return _core.field(positions, float(rc), float(gamma), float(K), float(mass), masses,
                       0.0 if truncation is None else float(truncation), rule, float(value), kernel,
                       None if probes is None else _indices(probes), exact, _progress(progress))


class Study:
    """A study of one particle set that keeps its stages, as the explorer does.

    Study(positions=None, **params): the particles (an (n, 3) array, kept without a copy when it is
    C-contiguous float64: do not change it in place while the study uses it), or else a Plummer sample
    of n particles with this seed. The parameters (all optional, set again with set()):

      n, seed          the sample (when no positions are given); default 10000 and 1
      rc, mass         the Plummer sphere's radius and total mass (every particle gets mass / n)
      gamma, K         the polytrope P = K rho^gamma; default 5/3 and 1
      per_shell        probes nearest each shell r/rc = 0, 1, 2 (default 30), or
      probes           explicit particle indices
      h_values         the h grid's main values (default 200), as ``sphx sweep --h-values``
      nn_window        "LO:HI" in % of N: the optima are taken over this window of N_n (default "0:100")
      emod_choice      which crossing |a| = |e| is the E_mod optimum: "nearest-er", "lowest-er",
                       "smallest-h"
      ratio, modulus   the double kernel: h_dir = ratio * h_mod, h_mod from ("emod", None),
                       ("neighbours", N) or ("eta", ETA)
      kernel           the smoothing kernel, one of SWEEP_KERNELS (default "m4"); changing it reruns
                       the grid, the densities and what follows, never the sample
      exact            f(x, gamma, K) -> (m, 3): the exact field at the probes (default: Plummer's)
      memory_limit     bytes (or "4G") a sweep may use; default: what this machine has free
      progress         progress(stage, fraction), called during long stages

    Each accessor computes only the stages its answer needs; counts() says what ran. Changing gamma
    reruns the pressure table, the curves and the optima, never the neighbours or the densities.
    Changing mass or K reruns nothing: grad P / rho (exact and SPH) scales by K mass^(gamma-1) and every
    error and h stays (with exact=f the curves and optima rerun, f called with the new K).
    """

    _SPECIAL = ("exact", "memory_limit", "progress")
    _WHOLE = {"n": 3, "seed": 0, "per_shell": 1, "h_values": 2}

    def __init__(self, positions=None, **params):
        self._s = _core.Study()
        self._own = positions is not None
        if self._own:
            given = [k for k in ("n", "seed") if k in params]
            if given:
                raise ValueError(f"{' and '.join(given)} choose a Plummer sample; this Study studies the positions given")
            self._s.set_particles(positions)
        self.set(**params)

    def set(self, **params):
        """Changes parameters (see the class); the next accessor recomputes what they invalidate.
        Nothing changes unless every value is valid."""
        p = self._s.params()
        names = [a for a in dir(p) if not a.startswith("_")]
        if "probes" in params and "per_shell" in params:
            raise TypeError("give probes or per_shell, not both")
        if getattr(self, "_own", False) and ("n" in params or "seed" in params):
            raise ValueError("n and seed choose a Plummer sample; this Study studies the positions given")
        if "kernel" in params:
            _check_kernel(params["kernel"], SWEEP_KERNELS)
        if params.get("exact") is not None and not callable(params["exact"]):
            raise TypeError("exact must be a callable f(x, gamma, K) or None")
        if "progress" in params:
            _progress(params["progress"])
        for key, value in params.items():
            if key in self._SPECIAL:
                continue
            if key not in names:
                raise TypeError(f"unknown parameter {key!r}; the parameters are: "
                                f"{', '.join(sorted(names + list(self._SPECIAL)))}")
            if key in ("rc", "mass", "gamma", "K", "ratio"):
                value = float(value)
            elif key in self._WHOLE:
                value = _whole(key, value, self._WHOLE[key])
            elif key == "probes":
                value = [int(i) for i in _indices(value)]
            elif key == "modulus":
                kind = value[0] if isinstance(value, (tuple, list)) and len(value) == 2 else None
                if kind == "neighbours":
                    value = (kind, _whole("the modulus neighbour count", value[1], 1))
                elif kind == "eta":
                    value = (kind, float(value[1]))
                elif kind != "emod":
                    raise ValueError(f"modulus must be ('emod', None), ('neighbours', N) or ('eta', ETA), not {value!r}")
            setattr(p, key, value)
        self._s.set_params(p)
        if "exact" in params:
            self._s.set_exact(params["exact"])
        if "memory_limit" in params:
            self._s.set_memory_limit(params["memory_limit"])
        if "progress" in params:
            self._s.set_progress(_progress(params["progress"]))
        return self

    def set_particles(self, positions):
        """Studies these particles from now on (n and seed are then not used)."""
        self._s.set_particles(positions)
        self._own = True
        return self

    @property
    def params(self):
        """The current parameters as a dict."""
        p = self._s.params()
        return {a: getattr(p, a) for a in dir(p) if not a.startswith("_")}

    @property
    def positions(self):
        """The particles studied: a read-only view of the array given (no copy), else the sample."""
        return self._s.positions()

    def probes(self):
        """The probes: dict of id (particle index) and shell (index into r/rc = 0, 1, 2, or -1)."""
        return self._s.probes()

    def grid(self):
        """Every h of the sweep's grid (the main values and their extension)."""
        return self._s.grid()

    def cost(self):
        """What the next optima() would cost: dict of seconds, peak_bytes and a sentence."""
        return self._s.cost()

    def curves(self):
        """E_r, E_mod, E_dir, cos_theta and N_n against h: one row per (probe, h), the columns of
        ``sphx sweep --out`` (id, shell, h, n_ngb, E_r, E_mod, E_dir, cos_theta, flags) and grad (rows, 3)."""
        return self._s.curves()

    def optima(self):
        """The optimal h per probe: the columns of ``sphx sweep --optima`` (flags as integers)."""
        out = self._s.optima()
        p = self._s.params()
        m = len(out["id"])
        out["nn_window"] = _np.full(m, p.nn_window)
        out["emod_choice"] = _np.full(m, p.emod_choice)
        out["kernel"] = _np.full(m, p.kernel)
        order = ["id", "shell", "r", "r_over_rc"]
        for s in ("Er", "Emod"):
            order += [f"h_{s}", f"n_ngb_{s}", f"E_r_at_{s}", f"E_mod_at_{s}", f"E_dir_at_{s}", f"cos_theta_at_{s}",
                      f"flags_{s}"]
        order += ["nn_window", "emod_choice", "kernel", "h_Er_global", "n_ngb_Er_global", "E_r_at_Er_global", "h_Emod_global",
                  "n_ngb_Emod_global", "crossings"]
        return {k: out[k] for k in order}

    def crossings(self):
        """Every crossing |a| = |e| (E_mod = 0) of each probe: id, h, n_ngb, E_r, E_dir."""
        return self._s.crossings()

    def double_kernel(self):
        """The double-kernel estimate per probe (modulus at h_mod, direction at h_dir = ratio * h_mod)."""
        return self._s.double_kernel()

    def field_at(self, probe, h):
        """eq. (3) at probe number `probe` (an index into probes()) for any h inside the grid (NaN
        outside it: below the grid no probe has a neighbour, so the estimate there is 0)."""
        return self._s.field_at(int(probe), float(h))

    def counts(self):
        """How many times each stage has run."""
        return self._s.counts()

    def sweep(self):
        """The whole sweep: dict of grid, curves, optima and crossings (as sphx.sweep returns)."""
        return {"grid": self.grid(), "curves": self.curves(), "optima": self.optima(), "crossings": self.crossings()}


def sweep(positions, rc, gamma, probes=None, per_shell=30, h_values=200, mass=1.0, K=1.0, nn_window="0:100",
          emod_choice="nearest-er", kernel="m4", exact=None, memory_limit=None, progress=None):
    """E_r, E_mod, E_dir and N_n against one h shared by all particles, and the optimal h per probe.

    The options and columns of ``sphx sweep``: probes (explicit indices) or per_shell probes nearest each
    shell r/rc = 0, 1, 2; h_values; nn_window; emod_choice; kernel (one of SWEEP_KERNELS). Returns a dict:
    grid (every h), curves (one row per probe and h), optima (one row per probe) and crossings, each a dict
    of arrays.
    """
    _check_kernel(kernel, SWEEP_KERNELS)
    params = dict(rc=rc, gamma=gamma, mass=mass, K=K, h_values=h_values, nn_window=nn_window,
                  emod_choice=emod_choice, kernel=kernel, exact=exact, memory_limit=memory_limit, progress=progress)
    if probes is not None:
        params["probes"] = probes
    else:
        params["per_shell"] = per_shell
    return Study(positions, **params).sweep()
