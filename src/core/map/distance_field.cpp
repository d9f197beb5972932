#include "pf_tracker/core/map/distance_field.hpp"

#include "pf_tracker/core/util/validation.hpp"

#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <thread>

#ifdef __linux__
#include <sys/mman.h>
#endif

namespace pf_tracker {
namespace {

constexpr int32_t kInf = std::numeric_limits<int32_t>::max();

// Lower envelope of parabolas (Felzenszwalb & Huttenlocher 2012) on one line of n samples with
// heights f (kInf = no site). Writes the squared distance and the feature of the winning sample.
struct Envelope {
  std::vector<int32_t> f, site, v, out_f, out_site;
  std::vector<double> z;
  explicit Envelope(int n) : f(n), site(n), v(n), out_f(n), out_site(n), z(n + 1) {}

  void run(int n) {
    int k = -1;
    for (int q = 0; q < n; ++q) {
      if (f[q] == kInf) continue;
      const double fq = static_cast<double>(f[q]) + static_cast<double>(q) * q;
      // Pop parabolas hidden by q; compare num / den > z[k] as num > z[k] * den (den > 0), dividing
      // only once for the parabola that stays.
      double num = 0.0, den = 1.0;
      while (k >= 0) {
        const int p = v[k];
        num = fq - (static_cast<double>(f[p]) + static_cast<double>(p) * p);
        den = 2.0 * (q - p);
        if (num > z[k] * den) break;
        --k;
      }
      ++k;
      v[k] = q;
      z[k] = k == 0 ? -std::numeric_limits<double>::infinity() : num / den;
      z[k + 1] = std::numeric_limits<double>::infinity();
    }
    if (k < 0) {
      std::fill(out_f.begin(), out_f.begin() + n, kInf);
      std::fill(out_site.begin(), out_site.begin() + n, DistanceField::kNone);
      return;
    }
    int j = 0;
    for (int q = 0; q < n; ++q) {
      while (z[j + 1] < q) ++j;
      const int p = v[j];
      out_f[q] = f[p] + (q - p) * (q - p);
      out_site[q] = site[p];
    }
  }
};

// Allocates n entries filled with value, asking Linux for transparent huge pages first: the field is
// tens of MB read at random, and 2 MB pages remove most TLB misses of a query.
void hugeAssign(std::vector<int32_t>& v, std::size_t n, int32_t value) {
  v.clear();
  v.shrink_to_fit();
  v.reserve(n);
#ifdef __linux__
  constexpr std::uintptr_t kHuge = 2u << 20;
  const auto begin = reinterpret_cast<std::uintptr_t>(v.data());
  const std::uintptr_t lo = (begin + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t hi = (begin + n * sizeof(int32_t)) & ~(kHuge - 1);
  if (hi > lo) madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
#endif
  v.assign(n, value);
}

// Runs body(begin, end) over [0, n) split across up to two threads (the build is memory-bound).
template <typename F>
void parallelFor(int n, F&& body) {
  const int threads = std::min(2, std::max(1, static_cast<int>(std::thread::hardware_concurrency())));
  if (threads == 1 || n < 8) {
    body(0, n);
    return;
  }
  std::thread helper([&] { body(n / 2, n); });
  body(0, n / 2);
  helper.join();
}

int32_t find(std::vector<int32_t>& parent, int32_t a) {
  while (parent[a] != a) {
    parent[a] = parent[parent[a]];
    a = parent[a];
  }
  return a;
}

}  // namespace

void DistanceField::build(const Eigen::Vector3d& origin_M, double resolution_m, const Eigen::Vector3i& size,
                          const std::vector<Eigen::Vector3i>& occupied) {
  requirePositive("distance field resolution_m", resolution_m);
  requireFinite("distance field origin_M", origin_M);
  if ((size.array() <= 0).any()) throw std::invalid_argument("distance field size must be > 0 on every axis");
  const double cells = static_cast<double>(size.x()) * size.y() * size.z();
  if (cells > 4.0e8) throw std::invalid_argument("distance field too large: " + std::to_string(cells) + " cells");
  origin_M_ = origin_M;
  resolution_m_ = resolution_m;
  setSize(size);
  hugeAssign(site_, static_cast<std::size_t>(cells), kNone);
  extra_label_.clear();
  occupied_cells_.clear();
  for (const auto& c : occupied) {
    if (!inside(c)) throw std::invalid_argument("distance field: occupied cell outside the grid");
    const int32_t i = index(c);
    site_[i] = i;
  }
  // Collect occupied cells in linear order (sorted, no duplicates).
  occupied_cells_.reserve(occupied.size());
  for (int32_t i = 0; i < static_cast<int32_t>(site_.size()); ++i) {
    if (site_[i] == i) occupied_cells_.push_back(i);
  }
  labelComponents(site_);  // uses site_ as union-find parent storage, then restores it
  transform();
  for (std::size_t k = 0; k < occupied_cells_.size(); ++k) site_[occupied_cells_[k]] = -2 - occupied_label_[k];
  occupied_label_.clear();
  occupied_label_.shrink_to_fit();
  wave_.reserve(std::size_t{1} << 15);  // a typical insertion's wavefront, so that the first one does not grow it
}

void DistanceField::labelComponents(std::vector<int32_t>& parent) {
  const int nx = size_.x(), ny = size_.y();
  const int32_t sy = nx, sz = nx * ny;
  // parent[i] == i for occupied cells, kNone for free cells. Union with the 13 earlier neighbours.
  for (const int32_t i : occupied_cells_) {
    const Eigen::Vector3i c = coords(i);
    for (int dz = -1; dz <= 0; ++dz) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          if (dz == 0 && (dy > 0 || (dy == 0 && dx >= 0))) continue;
          const Eigen::Vector3i n = c + Eigen::Vector3i(dx, dy, dz);
          if (!inside(n)) continue;
          const int32_t j = i + dx + dy * sy + dz * sz;
          if (parent[j] == kNone) continue;
          const int32_t a = find(parent, i), b = find(parent, j);
          if (a != b) parent[std::max(a, b)] = std::min(a, b);
        }
      }
    }
  }
  occupied_label_.resize(occupied_cells_.size());
  std::unordered_map<int32_t, int32_t> root_label;
  next_label_ = 0;
  for (std::size_t k = 0; k < occupied_cells_.size(); ++k) {
    const int32_t r = find(parent, occupied_cells_[k]);
    auto it = root_label.find(r);
    if (it == root_label.end()) it = root_label.emplace(r, next_label_++).first;
    occupied_label_[k] = it->second;
  }
  for (const int32_t i : occupied_cells_) parent[i] = i;
}

void DistanceField::transform() {
  const int nx = size_.x(), ny = size_.y(), nz = size_.z();
  std::vector<int32_t> d2;
  hugeAssign(d2, site_.size(), kInf);
  // Pass 1 (x): nearest occupied cell on each x line, two sweeps.
  parallelFor(nz, [&](int z_begin, int z_end) {
  for (int z = z_begin; z < z_end; ++z) {
    for (int y = 0; y < ny; ++y) {
      const int32_t row = nx * (y + ny * z);
      int last = -1;
      for (int x = 0; x < nx; ++x) {
        if (site_[row + x] == row + x) last = x;
        if (last >= 0) {
          d2[row + x] = (x - last) * (x - last);
          site_[row + x] = row + last;
        }
      }
      last = -1;
      for (int x = nx - 1; x >= 0; --x) {
        if (site_[row + x] == row + x) last = x;
        if (last >= 0) {
          const int32_t d = (x - last) * (x - last);
          if (d < d2[row + x]) {
            d2[row + x] = d;
            site_[row + x] = row + last;
          }
        }
      }
    }
  }
  });
  // Passes 2 (y) and 3 (z): lower envelopes along each line. Lines are processed in blocks of
  // kBlock neighbours in x so that every cache line is gathered and scattered once, not kBlock times.
  // The last pass does not write d2 back (only the sites are kept).
  constexpr int kBlock = 16;
  auto pass = [&](int n, int32_t stride, int outer, int32_t outer_stride, bool keep_d2) {
    parallelFor(outer, [&](int begin, int end) {
      std::vector<Envelope> env(kBlock, Envelope(n));
      for (int o = begin; o < end; ++o) {
        for (int x0 = 0; x0 < nx; x0 += kBlock) {
          const int nb = std::min(kBlock, nx - x0);
          const int32_t start = o * outer_stride + x0;
          for (int q = 0; q < n; ++q) {
            const int32_t* fr = d2.data() + start + q * stride;
            const int32_t* sr = site_.data() + start + q * stride;
            for (int b = 0; b < nb; ++b) {
              env[b].f[q] = fr[b];
              env[b].site[q] = sr[b];
            }
          }
          for (int b = 0; b < nb; ++b) env[b].run(n);
          for (int q = 0; q < n; ++q) {
            int32_t* fr = d2.data() + start + q * stride;
            int32_t* sr = site_.data() + start + q * stride;
            for (int b = 0; b < nb; ++b) {
              if (keep_d2) fr[b] = env[b].out_f[q];
              sr[b] = env[b].out_site[q];
            }
          }
        }
      }
    });
  };
  pass(ny, nx, nz, nx * ny, true);
  pass(nz, nx * ny, ny, nx, false);
}

void DistanceField::buildFromOctree(const octomap::OcTree& tree, double padding_m) {
  requireNonNegative("distance field padding_m", padding_m);
  const double res = tree.getResolution();
  const unsigned depth = tree.getTreeDepth();
  std::vector<Eigen::Vector3i> keys;
  Eigen::Vector3i kmin = Eigen::Vector3i::Constant(std::numeric_limits<int>::max());
  Eigen::Vector3i kmax = Eigen::Vector3i::Constant(std::numeric_limits<int>::min());
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    const octomap::OcTreeKey k = it.getIndexKey();
    const int n = 1 << (depth - it.getDepth());
    for (int dz = 0; dz < n; ++dz)
      for (int dy = 0; dy < n; ++dy)
        for (int dx = 0; dx < n; ++dx) {
          const Eigen::Vector3i c(k[0] + dx, k[1] + dy, k[2] + dz);
          kmin = kmin.cwiseMin(c);
          kmax = kmax.cwiseMax(c);
          keys.push_back(c);
        }
  }
  if (keys.empty()) {
    origin_M_ = Eigen::Vector3d::Zero();
    resolution_m_ = res;
    setSize(Eigen::Vector3i::Zero());
    site_.clear();
    occupied_cells_.clear();
    occupied_label_.clear();
    extra_label_.clear();
    return;
  }
  const int pad = static_cast<int>(std::ceil(padding_m / res));
  const Eigen::Vector3i lo = kmin - Eigen::Vector3i::Constant(pad);
  for (auto& c : keys) c -= lo;
  const int32_t center = static_cast<int32_t>(1u << (depth - 1));  // key of the voxel starting at 0
  const Eigen::Vector3d origin = (lo - Eigen::Vector3i::Constant(center)).cast<double>() * res;
  build(origin, res, kmax - kmin + Eigen::Vector3i::Constant(2 * pad + 1), keys);
}

Eigen::Vector3i DistanceField::coordsAt(const Eigen::Vector3d& p_M) const {
  // Clamped before the conversion so that far-away points cannot overflow int.
  const Eigen::Vector3d f = ((p_M - origin_M_) / resolution_m_).cwiseMax(-1e9).cwiseMin(1e9);
  return Eigen::Vector3i(static_cast<int>(std::floor(f.x())), static_cast<int>(std::floor(f.y())),
                         static_cast<int>(std::floor(f.z())));
}

int32_t DistanceField::cellAt(const Eigen::Vector3d& p_M) const {
  if (site_.empty() || !p_M.allFinite()) return kNone;
  const Eigen::Vector3i c = coordsAt(p_M);
  return inside(c) ? index(c) : kNone;
}

int32_t DistanceField::siteAt(const Eigen::Vector3d& p_M) const {
  const int32_t c = cellAt(p_M);
  return c == kNone ? kNone : siteOf(c);
}

int32_t DistanceField::siteAtClamped(const Eigen::Vector3d& p_M) const {
  if (site_.empty() || !p_M.allFinite()) return kNone;
  const Eigen::Vector3i c = coordsAt(p_M).cwiseMax(Eigen::Vector3i::Zero()).cwiseMin(size_ - Eigen::Vector3i::Ones());
  return siteOf(index(c));
}

int32_t DistanceField::nearestOccupied(const Eigen::Vector3d& p_M, double* dist_m) const {
  if (site_.empty() || !p_M.allFinite()) return kNone;
  const Eigen::Vector3d f = ((p_M - origin_M_) / resolution_m_ - Eigen::Vector3d::Constant(0.5))
                                .cwiseMax(-2.0)
                                .cwiseMin(size_.cast<double>() + Eigen::Vector3d::Constant(1.0));
  // floor without a libm call (f is finite and within [-2, size + 1]).
  const auto ifloor = [](double v) {
    const int i = static_cast<int>(v);
    return i - (v < static_cast<double>(i) ? 1 : 0);
  };
  const Eigen::Vector3i c0(ifloor(f.x()), ifloor(f.y()), ifloor(f.z()));
  int32_t best = kNone, last = kNone;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 8; ++k) {
    Eigen::Vector3i c = c0 + Eigen::Vector3i(k & 1, (k >> 1) & 1, (k >> 2) & 1);
    c = c.cwiseMax(Eigen::Vector3i::Zero()).cwiseMin(size_ - Eigen::Vector3i::Ones());
    const int32_t s = siteOf(index(c));
    if (s == kNone || s == last || s == best) continue;
    last = s;
    const double d2 = (closestPointOnCell(s, p_M) - p_M).squaredNorm();
    if (d2 < best_d2) {
      best_d2 = d2;
      best = s;
    }
  }
  if (dist_m) *dist_m = std::sqrt(best_d2);
  return best;
}

std::vector<int32_t> DistanceField::occupiedCells() const {
  std::vector<int32_t> out = occupied_cells_;
  for (const auto& kv : extra_label_) out.push_back(kv.first);
  return out;
}

std::size_t DistanceField::insertOccupied(const std::vector<Eigen::Vector3i>& cells, double propagation_range_m) {
  if (site_.empty()) return 0;
  const double range_cells = propagation_range_m / resolution_m_;
  // Squared distances are integers: d > range2 exactly when d > floor(range2).
  const int range2 = static_cast<int>(std::min(std::floor(range_cells * range_cells), 2.0e9));
  // FIFO wavefront in a reused buffer; each entry carries its cell coordinates so that popping
  // costs no index-to-coordinates conversion (the visiting order is the plain FIFO order).
  using Item = WaveItem;
  std::vector<Item>& queue = wave_;
  queue.clear();
  std::size_t added = 0;
  for (const auto& c : cells) {
    if (!inside(c)) continue;
    const int32_t i = index(c);
    if (isOccupied(i)) continue;
    ++added;
    // Join the component of an occupied neighbour, if any.
    int32_t label = kNone;
    for (int k = 0; k < 27 && label == kNone; ++k) {
      const Eigen::Vector3i n = c + Eigen::Vector3i(k % 3 - 1, (k / 3) % 3 - 1, k / 9 - 1);
      if (k == 13 || !inside(n)) continue;
      const int32_t j = index(n);
      if (isOccupied(j)) label = component(j);
    }
    if (label == kNone) label = next_label_++;
    extra_label_[i] = label;
    site_[i] = -2 - label;
    queue.push_back(Item{i, c});
  }
  const int32_t stride[3] = {1, size_.x(), size_.x() * size_.y()};
  for (std::size_t head = 0; head < queue.size(); ++head) {
    // Software pipelining: fetch the y/z neighbours of an entry a few places ahead in the queue (its
    // x neighbours share its cache line); the wavefront is otherwise bound by memory latency.
    constexpr std::size_t kAhead = 12;
    if (head + kAhead < queue.size()) {
      const int32_t a = queue[head + kAhead].cell;
      const int32_t lo = std::max<int32_t>(0, a - stride[2]);
      const int32_t hi = std::min<int32_t>(static_cast<int32_t>(site_.size()) - 1, a + stride[2]);
      prefetch(std::max(lo, a - stride[1]));
      prefetch(std::min(hi, a + stride[1]));
      prefetch(lo);
      prefetch(hi);
    }
    const int32_t i = queue[head].cell;
    const Eigen::Vector3i c = queue[head].c;
    const int32_t s = siteOf(i);
    const Eigen::Vector3i cs = coords(s);
    for (int k = 0; k < 6; ++k) {  // faces +x -x +y -y +z -z
      const int axis = k >> 1, step = (k & 1) ? -1 : 1;
      const int na = c[axis] + step;
      if (na < 0 || na >= size_[axis]) continue;
      const int32_t j = i + step * stride[axis];
      const int32_t sj = siteOf(j);
      if (sj == s) continue;
      Eigen::Vector3i n = c;
      n[axis] = na;
      const int d_new = (n - cs).squaredNorm();
      if (d_new > range2) continue;
      if (sj == kNone || d_new < (n - coords(sj)).squaredNorm()) {
        site_[j] = s;
        queue.push_back(Item{j, n});
      }
    }
  }
  if (queue.capacity() > (std::size_t{1} << 20)) std::vector<Item>().swap(queue);  // cap the kept buffer
  return added;
}

}  // namespace pf_tracker
