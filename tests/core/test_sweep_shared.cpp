// One sweep spread over ranks (sphx/sweep_shared.hpp), the ranks being threads of this process: any number
// of ranks gives the same bits, and the same numbers as one process to rounding.
#include <gtest/gtest.h>
#include <omp.h>

#include <atomic>
#include <barrier>
#include <bit>
#include <cmath>
#include <exception>
#include <thread>

#include "sphx/study.hpp"
#include "sphx/sweep_shared.hpp"

namespace sphx {
namespace {

// K ranks as threads: allgather through one slot per rank and two barriers. A rank that throws leaves the
// barrier, so the others finish (with an error of their own) instead of waiting for it.
class ThreadRanks {
 public:
  explicit ThreadRanks(int size) : m_size(size), m_slots(static_cast<std::size_t>(size)), m_barrier(size) {}

  class Rank final : public Collective {
   public:
    Rank(ThreadRanks& g, int r) : m_g(g), m_r(r) {}
    int rank() const override { return m_r; }
    int size() const override { return m_g.m_size; }
    void allgather(const std::vector<double>& mine, std::vector<double>& all,
                   const std::vector<std::size_t>& counts) override {
      if (counts.size() != static_cast<std::size_t>(m_g.m_size) || counts[static_cast<std::size_t>(m_r)] != mine.size())
        throw std::logic_error("allgather: the counts do not match");
      m_g.m_slots[static_cast<std::size_t>(m_r)] = mine;
      m_g.m_barrier.arrive_and_wait();
      all.clear();
      for (const std::vector<double>& s : m_g.m_slots) all.insert(all.end(), s.begin(), s.end());
      m_g.m_barrier.arrive_and_wait();
    }

   private:
    ThreadRanks& m_g;
    int m_r;
  };

  // f(rank) on every rank at once, each with `threads` OpenMP threads; the first exception is rethrown.
  template <class F>
  void run(int threads, F&& f) {
    std::vector<std::thread> pool;
    std::vector<std::exception_ptr> errors(static_cast<std::size_t>(m_size));
    for (int r = 0; r < m_size; ++r)
      pool.emplace_back([&, r] {
        omp_set_num_threads(threads);
        Rank rank(*this, r);
        try {
          f(rank);
        } catch (...) {
          errors[static_cast<std::size_t>(r)] = std::current_exception();
          m_barrier.arrive_and_drop();
        }
      });
    for (std::thread& t : pool) t.join();
    for (const std::exception_ptr& e : errors)
      if (e) std::rethrow_exception(e);
  }

 private:
  int m_size;
  std::vector<std::vector<double>> m_slots;
  std::barrier<> m_barrier;
};

StudyParams params(KernelKind kernel) {
  StudyParams p;
  p.n = 1500;
  p.rc = 0.25;
  p.seed = 7;
  p.probes = ShellProbes{3};
  p.hValues = 80;
  p.kernel = kernel;
  p.optimum.window = NeighbourWindow{2.0, 30.0};
  return p;
}

struct Ranks {
  std::vector<SharedSweep> byRank;
};

// The shared sweep of the study's sample on `ranks` ranks.
Ranks shared(Study& s, int ranks, int threads = 1) {
  const Polytrope eos{s.params().gamma, 1.0};
  std::vector<Vec3> exact;
  for (const ParticleId id : s.probes().ids)
    exact.push_back(exactPressureField(s.model(), eos, s.particles().positions().col(id)));
  Ranks out;
  out.byRank.resize(static_cast<std::size_t>(ranks));
  ThreadRanks group(ranks);
  group.run(threads, [&](Collective& c) {
    out.byRank[static_cast<std::size_t>(c.rank())] =
        sharedSweep(s.particles(), s.probes().ids, s.grid(), s.params().kernel, eos, exact, s.params().optimum, c);
  });
  return out;
}

bool same(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }
bool same(const Vec3& a, const Vec3& b) { return same(a.x(), b.x()) && same(a.y(), b.y()) && same(a.z(), b.z()); }

// Every number of two results, bit for bit; the first difference, or "".
std::string firstDifference(const SharedSweep& a, const SharedSweep& b) {
  if (a.curves.size() != b.curves.size() || a.optima.size() != b.optima.size()) return "sizes";
  for (std::size_t p = 0; p < a.curves.size(); ++p) {
    const ErrorCurve &x = a.curves[p].curve, &y = b.curves[p].curve;
    if (x.computed != y.computed || x.proven != y.proven || !same(x.tailBound, y.tailBound))
      return "curve " + std::to_string(p) + " length or bound";
    for (std::size_t k = 0; k < x.computed; ++k)
      if (!same(x.field[k], y.field[k]) || !same(x.eR[k], y.eR[k]) || x.nNgb[k] != y.nNgb[k] || x.flags[k] != y.flags[k])
        return "curve " + std::to_string(p) + " at k " + std::to_string(k);
    const ProbeOptima &o = a.optima[p], &q = b.optima[p];
    for (const auto& [u, v] : {std::pair{&o.byEr, &q.byEr}, std::pair{&o.byEmod, &q.byEmod},
                               std::pair{&o.globalEr, &q.globalEr}, std::pair{&o.globalEmod, &q.globalEmod}})
      if (!same(u->h, v->h) || !same(u->field, v->field) || u->nNgb != v->nNgb || u->flags != v->flags)
        return "optimum of probe " + std::to_string(p);
    if (o.crossings.size() != q.crossings.size()) return "crossings of probe " + std::to_string(p);
    for (std::size_t i = 0; i < o.crossings.size(); ++i)
      if (!same(o.crossings[i].h, q.crossings[i].h)) return "crossing of probe " + std::to_string(p);
  }
  return "";
}

TEST(SweepShared, AnyNumberOfRanksGivesTheSameBits) {
  for (const KernelKind kernel : {KernelKind::M4, KernelKind::WendlandC4}) {
    Study s(params(kernel));
    const Ranks one = shared(s, 1, 2);
    for (const int ranks : {2, 3, 5}) {
      const Ranks many = shared(s, ranks);
      for (int r = 0; r < ranks; ++r)
        EXPECT_EQ(firstDifference(one.byRank[0], many.byRank[static_cast<std::size_t>(r)]), "")
            << kernelName(kernel) << ", " << ranks << " ranks, rank " << r;
    }
  }
}

// A sample of 100 (50 chunks of 2, so ranks own uneven shares), a stiff gas (γ ≥ 2: the tail bound's other
// branch) and a soft one (γ ≤ 1/3: no tail bound, every curve to the grid's end).
TEST(SweepShared, SmallSamplesAndStiffOrSoftGasesGiveTheSameBitsToo) {
  for (const double gamma : {2.5, 0.3}) {
    StudyParams p = params(KernelKind::M5);
    p.n = 100;
    p.gamma = gamma;
    p.probes = ShellProbes{2};
    p.hValues = 20;
    p.optimum.window = NeighbourWindow{10.0, 60.0};
    Study s(p);
    const Ranks one = shared(s, 1);
    for (const int ranks : {3, 7})
      EXPECT_EQ(firstDifference(one.byRank[0], shared(s, ranks).byRank[0]), "") << "gamma " << gamma << ", " << ranks;
  }
}

// The same sweep as one process's Study, to rounding: the sums are only grouped differently.
TEST(SweepShared, AgreesWithOneProcess) {
  for (const KernelKind kernel : {KernelKind::M4, KernelKind::M6}) {
    Study s(params(kernel));
    const Ranks two = shared(s, 2);
    const SharedSweep& got = two.byRank[1];
    const std::vector<ProbeCurves>& want = s.curves();
    const std::vector<ProbeOptima>& wantOpt = s.optima();
    ASSERT_EQ(got.curves.size(), want.size());
    for (std::size_t p = 0; p < want.size(); ++p) {
      const ErrorCurve &x = got.curves[p].curve, &y = want[p].curve;
      EXPECT_EQ(x.computed, y.computed) << p;
      EXPECT_EQ(x.proven, y.proven) << p;
      double scale = 0.0;  // the largest field of the curve: its terms are no larger than the sum's scale
      for (std::size_t k = 0; k < y.computed; ++k) scale = std::max(scale, y.field[k].norm());
      for (std::size_t k = 0; k < std::min(x.computed, y.computed); ++k) {
        EXPECT_LE((x.field[k] - y.field[k]).norm(), 1e-11 * scale) << kernelName(kernel) << " probe " << p << " k " << k;
        EXPECT_EQ(x.nNgb[k], y.nNgb[k]);
      }
      EXPECT_NEAR(got.optima[p].globalEr.h, wantOpt[p].globalEr.h, 1e-6 * wantOpt[p].globalEr.h) << p;
      EXPECT_NEAR(got.optima[p].byEr.errors.eR, wantOpt[p].byEr.errors.eR, 1e-9) << p;
      EXPECT_EQ(got.optima[p].byEr.flags, wantOpt[p].byEr.flags) << p;
      EXPECT_EQ(got.optima[p].crossings.size(), wantOpt[p].crossings.size()) << p;
    }
  }
}

TEST(SweepShared, MoreRanksThanChunksIsRefused) {
  EXPECT_NO_THROW(ShareLayout::of(100, 50));
  EXPECT_THROW(ShareLayout::of(100, 51), std::invalid_argument);
  const ShareLayout l = ShareLayout::of(10000, 3);
  EXPECT_EQ(l.chunkSize, 157U);
  EXPECT_EQ(l.chunks, 64U);
  EXPECT_EQ(l.firstId(0), 0U);
  EXPECT_EQ(l.firstId(3), 10000U);
  for (std::size_t c = 0; c < l.chunks; ++c) {  // rank r owns chunks ⌊64r/3⌋ … ⌊64(r+1)/3⌋ − 1
    const int r = l.owner[c];
    EXPECT_LE(static_cast<std::size_t>(r) * 64 / 3, c);
    EXPECT_LT(c, static_cast<std::size_t>(r + 1) * 64 / 3);
  }
}

}  // namespace
}  // namespace sphx
