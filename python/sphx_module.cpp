// sphx._core: the core library on NumPy arrays (pybind11). The Python package sphx (sphx/__init__.py)
// shapes its results into dicts of columns and documents the calls; this file converts and computes.
//
// Arrays in: an (n, 3) C-contiguous float64 array is read where it lies (SharedPositions::borrow keeps a
// reference to it); anything else that NumPy can turn into one is converted once. Arrays out own the
// core's storage (a capsule per array): nothing is copied on the way out either.
// Computation runs with the GIL released. A long stage polls a WorkControl whose progress sink, on the
// calling thread, lets Python run its signal handlers (Ctrl-C, a notebook's interrupt) and calls the
// user's progress callback; either stops the work with the Python exception it raised.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <omp.h>

#include "sphx/cost.hpp"
#include "sphx/errors.hpp"
#include "sphx/estimators.hpp"
#include "sphx/field_engine.hpp"
#include "sphx/sampler.hpp"
#include "sphx/smoothing.hpp"
#include "sphx/study.hpp"

namespace py = pybind11;

namespace sphx::python {

namespace {

using InputArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// A reference to a Python object that may be dropped from any thread (the last copy of a study's
// particles can go while the GIL is released).
std::shared_ptr<const void> keepAlive(py::object obj) {
  return {new py::object(std::move(obj)), [](const void* p) {
            if (Py_IsInitialized() == 0) return;  // the interpreter is gone: nothing left to release
            py::gil_scoped_acquire gil;
            delete static_cast<const py::object*>(p);
          }};
}

std::string shapeText(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) s += (d > 0 ? ", " : "") + std::to_string(a.shape(d));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

InputArray asDoubles(const py::handle& obj, const char* what) {
  InputArray a = InputArray::ensure(obj);
  if (!a) throw py::type_error(std::string(what) + " must be an array of numbers");
  return a;
}

// The particles of an (n, 3) array: a view when it is C-contiguous float64, else one converted copy;
// with the array the view reads.
std::pair<SharedPositions, InputArray> positionsArray(const py::handle& obj) {
  InputArray a = asDoubles(obj, "positions");
  if (a.ndim() != 2 || a.shape(1) != 3) throw py::value_error("positions must be an (n, 3) array, not shape " + shapeText(a));
  if (a.shape(0) == 0) throw py::value_error("there are no particles");
  SharedPositions x = SharedPositions::borrow(a.data(), static_cast<std::size_t>(a.shape(0)), keepAlive(a));
  return {std::move(x), std::move(a)};
}

SharedPositions positionsFrom(const py::handle& obj) { return positionsArray(obj).first; }

Eigen::VectorXd massesFrom(const py::handle& obj, std::size_t n) {
  InputArray a = asDoubles(obj, "masses");
  if (a.ndim() != 1 || static_cast<std::size_t>(a.shape(0)) != n)
    throw py::value_error("masses must be an (n,) array for n = " + std::to_string(n) + " particles, not shape " +
                          shapeText(a));
  return Eigen::Map<const Eigen::VectorXd>(a.data(), a.shape(0));
}

IdList idsFrom(const py::handle& obj, std::size_t n) {
  auto a = py::array_t<long long, py::array::c_style | py::array::forcecast>::ensure(obj);
  if (!a || a.ndim() != 1) throw py::value_error("probes must be a 1-D sequence of particle indices");
  IdList ids(static_cast<std::size_t>(a.shape(0)));
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const long long v = a.at(static_cast<py::ssize_t>(k));
    if (v < 0 || static_cast<unsigned long long>(v) >= n)
      throw py::value_error("probe " + std::to_string(v) + " is not a particle index (0 … " + std::to_string(n - 1) + ")");
    ids[k] = static_cast<ParticleId>(v);
  }
  return ids;
}

template <class T>
py::array_t<T> arrayOf(std::vector<T>&& v) {
  auto* held = new std::vector<T>(std::move(v));
  py::capsule owner(held, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>({static_cast<py::ssize_t>(held->size())}, {static_cast<py::ssize_t>(sizeof(T))}, held->data(),
                        owner);
}

// One particle per row: the core's 3 × m columns are already laid out as a C-contiguous (m, 3) array.
py::array_t<double> rowsOf(Positions&& x) {
  auto* held = new Positions(std::move(x));
  py::capsule owner(held, [](void* p) { delete static_cast<Positions*>(p); });
  const auto d = static_cast<py::ssize_t>(sizeof(double));
  return py::array_t<double>({static_cast<py::ssize_t>(held->cols()), py::ssize_t{3}}, {3 * d, d}, held->data(), owner);
}

py::array_t<double> rowsOf(const std::vector<Vec3>& v) {
  Positions x(3, static_cast<Eigen::Index>(v.size()));
  for (std::size_t k = 0; k < v.size(); ++k) x.col(static_cast<Eigen::Index>(k)) = v[k];
  return rowsOf(std::move(x));
}

// E_r, E_mod, E_dir, cos Θ and the flags of m estimates, as columns named "E_r" + suffix, ….
struct ErrorColumns {
  std::vector<double> eR, eMod, eDir, cosT;
  std::vector<std::uint32_t> flags;
  explicit ErrorColumns(std::size_t m) : eR(m), eMod(m), eDir(m), cosT(m), flags(m) {}
  void set(std::size_t k, const ErrorTerms& t, std::uint32_t f) {
    eR[k] = t.eR;
    eMod[k] = t.eMod;
    eDir[k] = t.eDir;
    cosT[k] = t.cosTheta;
    flags[k] = f;
  }
  void into(py::dict& out, const std::string& suffix, const std::string& flagsKey) {
    out[py::str("E_r" + suffix)] = arrayOf(std::move(eR));
    out[py::str("E_mod" + suffix)] = arrayOf(std::move(eMod));
    out[py::str("E_dir" + suffix)] = arrayOf(std::move(eDir));
    out[py::str("cos_theta" + suffix)] = arrayOf(std::move(cosT));
    out[py::str(flagsKey)] = arrayOf(std::move(flags));
  }
};

void requirePositive(double v, const char* what) {
  if (!(v > 0.0) || !std::isfinite(v)) throw py::value_error(std::string(what) + " must be a finite number > 0");
}

// The WorkControl of one call: cancel when Python asks to stop. Made and read with the GIL held.
class Interrupts {
 public:
  explicit Interrupts(py::object progress) : m_progress(std::move(progress)) {}
  WorkControl control() {
    return WorkControl([this] { return m_stop.load(std::memory_order_relaxed); },
                       [this](std::string_view stage, double fraction) { poll(stage, fraction); });
  }
  // Runs f without the GIL; raises what a signal handler or the progress callback raised.
  template <class F>
  auto run(F&& f) {
    try {
      py::gil_scoped_release nogil;
      auto result = f();
      return result;
    } catch (...) {
      raise();  // an interrupt or a callback's exception came first and says more than what it caused (Cancelled)
      throw;
    }
  }
  void raise() {
    if (m_error) {
      py::error_already_set e = std::move(*m_error);
      m_error.reset();
      throw e;
    }
  }

 private:
  // The sink is called from one thread at a time, at most ~2000 times per stage.
  void poll(std::string_view stage, double fraction) {
    const bool onCaller = std::this_thread::get_id() == m_caller;
    if (!onCaller && m_progress.is_none()) return;
    py::gil_scoped_acquire gil;
    try {
      if (onCaller && PyErr_CheckSignals() != 0) throw py::error_already_set();
      if (!m_progress.is_none()) m_progress(std::string(stage), fraction);
    } catch (py::error_already_set& e) {
      if (!m_error) m_error = std::move(e);
      m_stop.store(true, std::memory_order_relaxed);
    }
  }
  py::object m_progress;
  std::thread::id m_caller = std::this_thread::get_id();
  std::atomic<bool> m_stop{false};
  std::optional<py::error_already_set> m_error;
};

// The exact field of a Python callable f(x, gamma, K) → (m, 3), at the columns of `at`.
std::vector<Vec3> callExact(const py::object& fn, const Positions& at, const Polytrope& eos) {
  py::gil_scoped_acquire gil;
  const py::object r = fn(rowsOf(Positions(at)), eos.gamma, eos.K);
  InputArray a = asDoubles(r, "the exact field");
  if (a.ndim() != 2 || a.shape(0) != at.cols() || a.shape(1) != 3)
    throw py::value_error("the exact field must return an (m, 3) array for m = " + std::to_string(at.cols()) +
                          " points, not shape " + shapeText(a));
  std::vector<Vec3> out(static_cast<std::size_t>(at.cols()));
  for (std::size_t k = 0; k < out.size(); ++k) {
    out[k] = Vec3(a.at(k, 0), a.at(k, 1), a.at(k, 2));
    if (!out[k].allFinite()) throw py::value_error("the exact field must be finite at every point (row " + std::to_string(k) + ")");
  }
  return out;
}

MemoryLimit detectedLimit() { return availableMemory(omp_get_max_threads()); }

PlummerModel modelOf(double rc, double mass, double truncation) {
  if (truncation < 0.0 || std::isnan(truncation)) throw py::value_error("truncation must be a radius > 0, or None");
  return PlummerModel(rc, mass, truncation > 0.0 ? truncation : PlummerModel::kNoTruncation);
}

py::dict field(const py::handle& pos, double rc, double gamma, double K, double mass, const py::object& masses,
               double truncation, const std::string& rule, double ruleValue, const std::string& kernelName,
               const py::object& probes, const py::object& exact, const py::object& progress) {
  requirePositive(gamma, "gamma");
  const KernelKind kernel = parseKernel(kernelName);
  requirePositive(K, "K");
  const PlummerModel model = modelOf(rc, mass, truncation);
  const Polytrope eos{gamma, K};
  SharedPositions x = positionsFrom(pos);
  const std::size_t n = x.size();
  const ParticleSet ps = masses.is_none() ? ParticleSet::equalMass(std::move(x), mass)
                                          : ParticleSet(std::move(x), massesFrom(masses, n));
  SmoothingRule r = UniformH{ruleValue};
  if (rule == "neighbours") {
    if (!(ruleValue >= 1.0) || ruleValue != std::floor(ruleValue)) throw py::value_error("neighbours must be a whole number >= 1");
    r = FixedNeighbours{static_cast<std::size_t>(ruleValue)};
  } else if (rule == "eta") {
    r = EtaRule{ruleValue};
  } else {
    requirePositive(ruleValue, "h");
  }
  checkSmoothingRule(r, n, kernel);
  const IdList ids = probes.is_none() ? allParticles(n) : idsFrom(probes, n);

  Interrupts interrupts(progress);
  const WorkControl control = interrupts.control();
  FieldEstimate f = interrupts.run([&] { return sphPressureField(ps, eos, r, ids, kernel, control); });
  interrupts.raise();

  const std::size_t m = ids.size();
  Positions at(3, static_cast<Eigen::Index>(m));
  for (std::size_t k = 0; k < m; ++k) at.col(static_cast<Eigen::Index>(k)) = ps.positions().col(ids[k]);
  std::vector<Vec3> e;
  std::vector<double> rhoExact;
  if (exact.is_none()) {
    e.resize(m);
    rhoExact.resize(m);
    for (std::size_t k = 0; k < m; ++k) {
      e[k] = exactPressureField(model, eos, at.col(static_cast<Eigen::Index>(k)));
      rhoExact[k] = model.density(at.col(static_cast<Eigen::Index>(k)).norm());
    }
  } else {
    e = callExact(exact, at, eos);
  }
  std::vector<double> radius(m);
  ErrorColumns errors(m);
  for (std::size_t k = 0; k < m; ++k) {
    const ErrorTerms t = decomposeError(e[k], f.field.col(static_cast<Eigen::Index>(k)));
    radius[k] = at.col(static_cast<Eigen::Index>(k)).norm();
    errors.set(k, t, t.flags);
  }
  py::dict out;
  out["id"] = arrayOf(IdList(f.ids));
  out["x"] = rowsOf(std::move(at));
  out["r"] = arrayOf(std::move(radius));
  out["h"] = arrayOf(std::move(f.h));
  out["n_ngb"] = arrayOf(std::move(f.neighbours));
  out["rho"] = arrayOf(std::move(f.rho));
  if (exact.is_none()) out["rho_exact"] = arrayOf(std::move(rhoExact));
  out["grad"] = rowsOf(std::move(f.field));
  out["exact"] = rowsOf(e);
  errors.into(out, "", "flags");
  out["pairs"] = f.pairs;
  return out;
}

py::array_t<double> sample(std::size_t n, double rc, std::uint64_t seed, double mass, double truncation) {
  if (n == 0) throw py::value_error("n must be >= 1");
  const PlummerModel model = modelOf(rc, mass, truncation);
  Positions x;
  {
    py::gil_scoped_release nogil;
    x = samplePlummer(model, n, seed);
  }
  return rowsOf(std::move(x));
}

// A Study with what Python gives it: the particles' owner, the exact field, the limit, the progress.
class PyStudy {
 public:
  PyStudy() {
    m_study.setMemoryLimit([this] { return m_limit ? *m_limit : detectedLimit(); });
  }

  StudyParams params() const { return m_study.params(); }
  void setParams(const StudyParams& p) {
    requireIdle();
    m_study.setParams(p);
  }

  void setParticles(const py::handle& pos) {
    requireIdle();
    auto [x, array] = positionsArray(pos);
    m_sourceArray = std::move(array);  // the array given (the caller's own unless it was converted)
    m_study.setParticles(std::move(x));
  }
  void setExact(const py::object& fn) {
    requireIdle();
    if (fn.is_none()) {
      m_study.setExactField({});
      return;
    }
    if (!PyCallable_Check(fn.ptr())) throw py::type_error("exact must be a callable f(x, gamma, K) or None");
    auto held = std::make_shared<py::object>(fn);
    m_study.setExactField([held](const Positions& at, const Polytrope& eos) { return callExact(*held, at, eos); });
  }
  void setMemoryLimit(const py::object& bytes) {
    requireIdle();
    if (bytes.is_none()) {
      m_limit.reset();
    } else if (py::isinstance<py::str>(bytes)) {
      m_limit = MemoryLimit{parseByteSize(bytes.cast<std::string>()), "memory_limit"};
    } else {
      const double b = bytes.cast<double>();
      if (!(b > 0.0) || !std::isfinite(b)) throw py::value_error("memory_limit must be a number of bytes > 0");
      m_limit = MemoryLimit{static_cast<std::uint64_t>(b), "memory_limit"};
    }
  }
  void setProgress(const py::object& fn) {
    requireIdle();
    m_progress = fn;
  }

  // One computation at a time: the stages are not for two threads at once, nor for the study's own
  // callbacks (the flag is read and set with the GIL held).
  void requireIdle() const {
    if (m_busy)
      throw std::runtime_error("this Study is computing (in another thread, or this is its own callback): use one "
                               "Study per thread, and do not use a Study from its own callbacks");
  }
  template <class F>
  auto compute(F&& f) {
    requireIdle();
    Interrupts interrupts(m_progress);
    m_study.setControl(interrupts.control());
    m_busy = true;
    struct Reset {
      PyStudy& s;
      ~Reset() {
        s.m_study.setControl({});
        s.m_busy = false;
      }
    } reset{*this};
    auto r = interrupts.run(std::forward<F>(f));
    interrupts.raise();
    return r;
  }

  // The particles the study reads: the caller's array itself where it was borrowed, else a copy.
  py::array positions() {
    const ParticleSet& ps = *compute([&] { return &m_study.particles(); });
    if (m_sourceArray && ps.positions().data() == m_sourceArray->data()) {
      py::array view = m_sourceArray->attr("view")();
      view.attr("flags").attr("writeable") = false;
      return view;
    }
    return rowsOf(Positions(ps.positions()));
  }

  py::dict probes() {
    const ProbeSet p = compute([&] { return m_study.probes(); });
    py::dict out;
    out["id"] = arrayOf(IdList(p.ids));
    out["shell"] = arrayOf(std::vector<int>(p.shell));
    return out;
  }
  py::array_t<double> grid() {
    const HGrid g = compute([&] { return m_study.grid(); });
    std::vector<double> h(g.size());
    for (std::size_t k = 0; k < h.size(); ++k) h[k] = g.h(k);
    return arrayOf(std::move(h));
  }
  py::dict cost() {
    const SweepCost c = compute([&] { return m_study.pendingCost(); });
    py::dict out;
    out["seconds"] = c.seconds();
    out["peak_bytes"] = c.peakBytes;
    out["text"] = describeCost(c);
    return out;
  }

  // One row per (probe, computed h), the columns of `sphx sweep --out` (and the SPH vector at each).
  py::dict curves() {
    const std::vector<ProbeCurves>* cv = compute([&] { return &m_study.curves(); });
    const ProbeSet& pr = m_study.probes();
    const HGrid& g = m_study.grid();
    std::size_t rows = 0;
    for (const ProbeCurves& c : *cv) rows += c.curve.computed;
    IdList id;
    std::vector<int> shell;
    std::vector<double> h, eR, eMod, eDir, cosT;
    std::vector<std::uint32_t> nn, flags;
    Positions grad(3, static_cast<Eigen::Index>(rows));
    for (auto* v : {&h, &eR, &eMod, &eDir, &cosT}) v->reserve(rows);
    std::size_t row = 0;
    for (std::size_t q = 0; q < cv->size(); ++q) {
      const ErrorCurve& c = (*cv)[q].curve;
      for (std::size_t k = 0; k < c.computed; ++k, ++row) {
        id.push_back(pr.ids[q]);
        shell.push_back(pr.shell[q]);
        h.push_back(g.h(k));
        nn.push_back(c.nNgb[k]);
        eR.push_back(c.eR[k]);
        eMod.push_back(c.eMod[k]);
        eDir.push_back(c.eDir[k]);
        cosT.push_back(c.cosTheta[k]);
        flags.push_back(c.flags[k]);
        grad.col(static_cast<Eigen::Index>(row)) = c.field[k];
      }
    }
    py::dict out;
    out["id"] = arrayOf(std::move(id));
    out["shell"] = arrayOf(std::move(shell));
    out["h"] = arrayOf(std::move(h));
    out["n_ngb"] = arrayOf(std::move(nn));
    out["E_r"] = arrayOf(std::move(eR));
    out["E_mod"] = arrayOf(std::move(eMod));
    out["E_dir"] = arrayOf(std::move(eDir));
    out["cos_theta"] = arrayOf(std::move(cosT));
    out["flags"] = arrayOf(std::move(flags));
    out["grad"] = rowsOf(std::move(grad));
    return out;
  }

  // One row per probe, the numeric columns of `sphx sweep --optima` (the package adds the two words).
  py::dict optima() {
    const std::vector<ProbeOptima>* op = compute([&] { return &m_study.optima(); });
    const ProbeSet& pr = m_study.probes();
    const ParticleSet& ps = m_study.particles();
    const double rc = m_study.params().rc;
    const std::size_t m = op->size();
    py::dict out;
    std::vector<double> r(m), rOverRc(m);
    for (std::size_t q = 0; q < m; ++q) {
      r[q] = ps.positions().col(pr.ids[q]).norm();
      rOverRc[q] = r[q] / rc;
    }
    out["id"] = arrayOf(IdList(pr.ids));
    out["shell"] = arrayOf(std::vector<int>(pr.shell));
    out["r"] = arrayOf(std::move(r));
    out["r_over_rc"] = arrayOf(std::move(rOverRc));
    auto optimum = [&](const char* suffix, auto pick) {
      std::vector<double> h(m);
      std::vector<std::uint32_t> nn(m);
      ErrorColumns errors(m);
      for (std::size_t q = 0; q < m; ++q) {
        const Optimum& o = pick((*op)[q]);
        h[q] = o.h;
        nn[q] = o.nNgb;
        errors.set(q, o.errors, o.flags);
      }
      const std::string s = suffix;
      out[py::str("h_" + s)] = arrayOf(std::move(h));
      out[py::str("n_ngb_" + s)] = arrayOf(std::move(nn));
      errors.into(out, "_at_" + s, "flags_" + s);
    };
    optimum("Er", [](const ProbeOptima& o) -> const Optimum& { return o.byEr; });
    optimum("Emod", [](const ProbeOptima& o) -> const Optimum& { return o.byEmod; });
    std::vector<double> hEr(m), eREr(m), hEmod(m);
    std::vector<std::uint32_t> nnEr(m), nnEmod(m), crossings(m);
    for (std::size_t q = 0; q < m; ++q) {
      const ProbeOptima& o = (*op)[q];
      hEr[q] = o.globalEr.h;
      nnEr[q] = o.globalEr.nNgb;
      eREr[q] = o.globalEr.errors.eR;
      hEmod[q] = o.globalEmod.h;
      nnEmod[q] = o.globalEmod.nNgb;
      crossings[q] = static_cast<std::uint32_t>(o.crossings.size());
    }
    out["h_Er_global"] = arrayOf(std::move(hEr));
    out["n_ngb_Er_global"] = arrayOf(std::move(nnEr));
    out["E_r_at_Er_global"] = arrayOf(std::move(eREr));
    out["h_Emod_global"] = arrayOf(std::move(hEmod));
    out["n_ngb_Emod_global"] = arrayOf(std::move(nnEmod));
    out["crossings"] = arrayOf(std::move(crossings));
    return out;
  }

  // Every crossing |a| = |e| of every probe: the columns of `sphx sweep --crossings`.
  py::dict crossings() {
    const std::vector<ProbeOptima>* op = compute([&] { return &m_study.optima(); });
    const ProbeSet& pr = m_study.probes();
    IdList id;
    std::vector<double> h, eR, eDir;
    std::vector<std::uint32_t> nn;
    for (std::size_t q = 0; q < op->size(); ++q)
      for (const Crossing& c : (*op)[q].crossings) {
        id.push_back(pr.ids[q]);
        h.push_back(c.h);
        nn.push_back(c.nNgb);
        eR.push_back(c.eR);
        eDir.push_back(c.eDir);
      }
    py::dict out;
    out["id"] = arrayOf(std::move(id));
    out["h"] = arrayOf(std::move(h));
    out["n_ngb"] = arrayOf(std::move(nn));
    out["E_r"] = arrayOf(std::move(eR));
    out["E_dir"] = arrayOf(std::move(eDir));
    return out;
  }

  py::dict doubleKernel() {
    const std::vector<DoubleKernelEstimate>* dk = compute([&] { return &m_study.doubleKernel(); });
    const std::vector<ProbeCurves>& cv = m_study.curves();
    const std::size_t m = dk->size();
    std::vector<double> hMod(m), hDir(m);
    std::vector<std::uint32_t> nnMod(m), nnDir(m);
    std::vector<Vec3> grad(m), exact(m);
    ErrorColumns errors(m);
    for (std::size_t q = 0; q < m; ++q) {
      const DoubleKernelEstimate& d = (*dk)[q];
      hMod[q] = d.hMod;
      hDir[q] = d.hDir;
      nnMod[q] = d.nNgbMod;
      nnDir[q] = d.nNgbDir;
      errors.set(q, d.errors, d.errors.flags);
      grad[q] = d.field;
      exact[q] = cv[q].exact;
    }
    py::dict out;
    out["id"] = arrayOf(IdList(m_study.probes().ids));
    out["h_mod"] = arrayOf(std::move(hMod));
    out["h_dir"] = arrayOf(std::move(hDir));
    out["n_ngb_mod"] = arrayOf(std::move(nnMod));
    out["n_ngb_dir"] = arrayOf(std::move(nnDir));
    out["grad"] = rowsOf(grad);
    out["exact"] = rowsOf(exact);
    errors.into(out, "", "flags");
    return out;
  }

  py::array_t<double> fieldAt(std::size_t p, double h) {
    const Vec3 v = compute([&] {
      if (p >= m_study.probes().ids.size())
        throw std::out_of_range("probe " + std::to_string(p) + " is not one of the " +
                                std::to_string(m_study.probes().ids.size()) + " probes");
      return m_study.fieldAt(p, h);
    });
    return arrayOf(std::vector<double>{v.x(), v.y(), v.z()});
  }

  py::dict counts() const {
    const StageCounts& c = m_study.counts();
    py::dict out;
    out["particles"] = c.particles;
    out["probes"] = c.probes;
    out["grid"] = c.grid;
    out["neighbourhoods"] = c.neighbourhoods;
    out["geometry"] = c.geometry;
    out["densities"] = c.densities;
    out["pressure"] = c.pressure;
    out["curves"] = c.curves;
    out["optima"] = c.optima;
    out["double_kernel"] = c.doubleKernel;
    return out;
  }

 private:
  Study m_study;
  std::optional<MemoryLimit> m_limit;
  py::object m_progress = py::none();
  std::optional<InputArray> m_sourceArray;
  bool m_busy = false;
};

}  // namespace

}  // namespace sphx::python

using namespace sphx;          // NOLINT: the module's definitions below name the core's types throughout
using namespace sphx::python;  // NOLINT

PYBIND11_MODULE(_core, m) {
  m.doc() = "sphx core: SPH pressure-force errors on NumPy arrays (see the sphx package)";
  m.attr("__version__") = SPHX_VERSION;
  m.attr("isa") = wholeFieldIsa();

  static py::exception<Cancelled> cancelled(m, "Cancelled", PyExc_KeyboardInterrupt);
  static py::exception<MemoryRefused> refused(m, "MemoryRefused", PyExc_MemoryError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Cancelled& e) {
      cancelled(e.what());
    } catch (const MemoryRefused& e) {
      refused(e.what());
    }
  });

  m.def("sample", &sample, py::arg("n"), py::arg("rc"), py::arg("seed"), py::arg("mass"), py::arg("truncation"));
  m.def("field", &field, py::arg("positions"), py::arg("rc"), py::arg("gamma"), py::arg("K"), py::arg("mass"),
        py::arg("masses"), py::arg("truncation"), py::arg("rule"), py::arg("rule_value"), py::arg("kernel"), py::arg("probes"),
        py::arg("exact"), py::arg("progress"));
  m.def("kernel_names", [] {
    std::vector<std::string> names;
    for (const KernelKind k : kKernelKinds) names.push_back(kernelName(k));
    return names;
  });
  m.def("error_flag_names", &errorFlagNames, py::arg("flags"));
  m.def("optimum_flag_names", &optimumFlagNames, py::arg("flags"));

  py::class_<StudyParams>(m, "StudyParams")
      .def(py::init<>())
      .def_readwrite("n", &StudyParams::n)
      .def_readwrite("rc", &StudyParams::rc)
      .def_readwrite("seed", &StudyParams::seed)
      .def_readwrite("mass", &StudyParams::mass)
      .def_readwrite("gamma", &StudyParams::gamma)
      .def_readwrite("K", &StudyParams::K)
      .def_readwrite("h_values", &StudyParams::hValues)
      .def_readwrite("ratio", &StudyParams::ratio)
      .def_property(
          "kernel", [](const StudyParams& p) { return kernelName(p.kernel); },
          [](StudyParams& p, const std::string& k) { p.kernel = parseKernel(k); })
      .def_property(
          "per_shell",
          [](const StudyParams& p) -> py::object {
            if (const auto* s = std::get_if<ShellProbes>(&p.probes)) return py::int_(s->perShell);
            return py::none();
          },
          [](StudyParams& p, std::size_t n) { p.probes = ShellProbes{n}; })
      .def_property(
          "probes",
          [](const StudyParams& p) -> py::object {
            if (const auto* e = std::get_if<ExplicitProbes>(&p.probes)) return py::cast(e->ids);
            return py::none();
          },
          [](StudyParams& p, const IdList& ids) { p.probes = ExplicitProbes{ids}; })
      .def_property(
          "nn_window", [](const StudyParams& p) { return windowText(p.optimum.window); },
          [](StudyParams& p, const std::string& w) { p.optimum.window = parseNeighbourWindow(w); })
      .def_property(
          "emod_choice", [](const StudyParams& p) { return modulusChoiceName(p.optimum.modulus); },
          [](StudyParams& p, const std::string& c) { p.optimum.modulus = parseModulusChoice(c); })
      .def_property(
          "modulus",
          [](const StudyParams& p) -> py::object {
            if (const auto* c = std::get_if<ModulusFromCount>(&p.modulus)) return py::make_tuple("neighbours", c->neighbours);
            if (const auto* e = std::get_if<ModulusFromEta>(&p.modulus)) return py::make_tuple("eta", e->eta);
            return py::make_tuple("emod", py::none());
          },
          [](StudyParams& p, const py::tuple& t) {
            const auto kind = t[0].cast<std::string>();
            if (kind == "emod") p.modulus = ModulusFromEmod{};
            else if (kind == "neighbours") p.modulus = ModulusFromCount{t[1].cast<std::size_t>()};
            else if (kind == "eta") p.modulus = ModulusFromEta{t[1].cast<double>()};
            else throw py::value_error("modulus must be 'emod', ('neighbours', N) or ('eta', ETA), not " + kind);
          });

  py::class_<PyStudy>(m, "Study")
      .def(py::init<>())
      .def("params", &PyStudy::params)
      .def("set_params", &PyStudy::setParams)
      .def("set_particles", &PyStudy::setParticles)
      .def("set_exact", &PyStudy::setExact)
      .def("set_memory_limit", &PyStudy::setMemoryLimit)
      .def("set_progress", &PyStudy::setProgress)
      .def("positions", &PyStudy::positions)
      .def("probes", &PyStudy::probes)
      .def("grid", &PyStudy::grid)
      .def("cost", &PyStudy::cost)
      .def("curves", &PyStudy::curves)
      .def("optima", &PyStudy::optima)
      .def("crossings", &PyStudy::crossings)
      .def("double_kernel", &PyStudy::doubleKernel)
      .def("field_at", &PyStudy::fieldAt)
      .def("counts", &PyStudy::counts);
}
