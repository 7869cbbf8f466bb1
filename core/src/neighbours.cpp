#include "sphx/neighbours.hpp"

#include <mutex>
#include <nanoflann.hpp>

namespace sphx {

namespace {

// nanoflann's dataset concept over the kept columns.
struct ColumnCloud {
  SharedPositions held;
  const double* pts = held.data();
  std::size_t kdtree_get_point_count() const { return held.size(); }
  double kdtree_get_pt(std::size_t i, std::size_t dim) const { return pts[3 * i + dim]; }
  template <class Box>
  bool kdtree_get_bbox(Box& /*unused*/) const {
    return false;
  }
};

using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, ColumnCloud>,
                                                 ColumnCloud, 3, ParticleId>;

// Appends straight into our own Neighbour type (nanoflann's RadiusResultSet would need a copy).
class RadiusCollector {
 public:
  RadiusCollector(double radius2, std::vector<Neighbour>& out) : m_radius2(radius2), m_out(out) {}
  void init() { m_out.clear(); }
  std::size_t size() const { return m_out.size(); }
  bool full() const { return true; }
  bool addPoint(double dist2, ParticleId index) {
    if (dist2 < m_radius2) m_out.push_back({index, dist2});
    return true;
  }
  double worstDist() const { return m_radius2; }

 private:
  double m_radius2;
  std::vector<Neighbour>& m_out;
};

constexpr std::size_t kLeafSize = 16;

}  // namespace

// The tree is built on the first search (thread-safe): a set whose every query goes to the
// whole-field engine never pays for it (0.25 s at N = 10⁶).
struct NeighbourIndex::Impl {
  ColumnCloud cloud;
  std::once_flag once;
  std::unique_ptr<Tree> built;
  explicit Impl(SharedPositions p) : cloud{std::move(p)} {}
  const Tree& tree() {
    std::call_once(once, [this] {
      built = std::make_unique<Tree>(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(kLeafSize));
    });
    return *built;
  }
};

NeighbourIndex::NeighbourIndex(SharedPositions points) : m_impl(std::make_unique<Impl>(std::move(points))) {}
NeighbourIndex::~NeighbourIndex() = default;
NeighbourIndex::NeighbourIndex(NeighbourIndex&&) noexcept = default;
NeighbourIndex& NeighbourIndex::operator=(NeighbourIndex&&) noexcept = default;

PositionsView NeighbourIndex::points() const noexcept { return m_impl->cloud.held.view(); }
std::size_t NeighbourIndex::size() const noexcept { return m_impl->cloud.kdtree_get_point_count(); }

void NeighbourIndex::withinRadius(const Vec3& centre, double radius, std::vector<Neighbour>& out) const {
  RadiusCollector collector(radius * radius, out);
  collector.init();
  if (size() == 0 || !(radius > 0.0)) return;
  m_impl->tree().findNeighbors(collector, centre.data(), nanoflann::SearchParams(32, 0.0F, false));
}

void NeighbourIndex::nearest(const Vec3& centre, std::size_t k, std::vector<Neighbour>& out) const {
  k = std::min(k, size());
  std::vector<ParticleId> ids(k);
  std::vector<double> d2(k);
  nanoflann::KNNResultSet<double, ParticleId> result(k);
  result.init(ids.data(), d2.data());
  if (k > 0) m_impl->tree().findNeighbors(result, centre.data(), nanoflann::SearchParams());
  out.resize(result.size());
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = {ids[i], d2[i]};
}

}  // namespace sphx
