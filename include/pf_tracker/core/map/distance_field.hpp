// Exact Euclidean distance field over a voxel grid, with the nearest occupied voxel per cell and the
// connected component (26-neighbourhood) of every occupied voxel. Pure C++, no ROS.
//
// The grid is axis-aligned in the map frame M. Cell (i, j, k) spans
// origin_M + [i, i+1) x [j, j+1) x [k, k+1) * resolution. For every cell the field stores the linear
// index of the occupied cell whose centre is nearest to the cell's centre (Felzenszwalb-Huttenlocher
// separable transform, exact; O(cells)). Occupied cells added later are propagated by a local
// wavefront (face-neighbour vector propagation, rarely a cell off) limited to `propagation_range_m`.
#pragma once

#include <Eigen/Geometry>

#include <cstdint>
#include <unordered_map>
#include <vector>

namespace octomap {
class OcTree;
}

// The per-query cell helpers below are called dozens of times per obstacle query; GCC at -O2 keeps
// them out of line (and, in the shared core library, behind the PLT) unless told otherwise.
#define PF_FIELD_INLINE inline __attribute__((always_inline))

namespace pf_tracker {

class DistanceField {
 public:
  static constexpr int32_t kNone = -1;

  /// Builds the field. occupied: cell coordinates inside [0, size). Throws std::invalid_argument on
  /// a non-positive resolution or size, or an occupied cell outside the grid.
  void build(const Eigen::Vector3d& origin_M, double resolution_m, const Eigen::Vector3i& size,
             const std::vector<Eigen::Vector3i>& occupied);

  /// Builds from every occupied leaf of `tree` (pruned leaves expanded to voxels). The grid is the
  /// occupied bounding box plus `padding_m` on every side, aligned with the tree's voxels (cell centres =
  /// voxel centres). An empty tree gives an empty field (hasObstacles() == false).
  void buildFromOctree(const octomap::OcTree& tree, double padding_m);

  /// Marks cells occupied and updates the field around them (wavefront up to propagation_range_m).
  /// Cells outside the grid are skipped; returns how many cells became occupied.
  std::size_t insertOccupied(const std::vector<Eigen::Vector3i>& cells, double propagation_range_m);

  bool hasObstacles() const { return !occupied_cells_.empty() || !extra_label_.empty(); }
  std::size_t occupiedCount() const { return occupied_cells_.size() + extra_label_.size(); }
  std::size_t cellCount() const { return site_.size(); }
  const Eigen::Vector3d& origin() const { return origin_M_; }
  double resolution() const { return resolution_m_; }
  const Eigen::Vector3i& size() const { return size_; }

  /// Linear index of the cell containing p_M, or kNone outside the grid.
  int32_t cellAt(const Eigen::Vector3d& p_M) const;
  /// Cell coordinates of p_M (may be outside the grid).
  Eigen::Vector3i coordsAt(const Eigen::Vector3d& p_M) const;
  PF_FIELD_INLINE int32_t index(const Eigen::Vector3i& c) const { return c.x() + size_.x() * (c.y() + size_.y() * c.z()); }
  PF_FIELD_INLINE Eigen::Vector3i coords(int32_t cell) const {
    // Division-free: a quotient from the double reciprocal is off by at most one, then corrected
    // (cells < 4e8, so the product's error is far below one). Queries call this dozens of times.
    const int32_t nx = size_.x(), nxy = nx * size_.y();
    int32_t z = static_cast<int32_t>(cell * inv_nxy_);
    int32_t r = cell - z * nxy;
    if (r < 0) {
      --z;
      r += nxy;
    } else if (r >= nxy) {
      ++z;
      r -= nxy;
    }
    int32_t y = static_cast<int32_t>(r * inv_nx_);
    int32_t x = r - y * nx;
    if (x < 0) {
      --y;
      x += nx;
    } else if (x >= nx) {
      ++y;
      x -= nx;
    }
    return Eigen::Vector3i(x, y, z);
  }
  bool inside(const Eigen::Vector3i& c) const {
    return c.x() >= 0 && c.y() >= 0 && c.z() >= 0 && c.x() < size_.x() && c.y() < size_.y() && c.z() < size_.z();
  }
  PF_FIELD_INLINE Eigen::Vector3d cellCenter(int32_t cell) const {
    return origin_M_ + (coords(cell).cast<double>() + Eigen::Vector3d::Constant(0.5)) * resolution_m_;
  }
  /// Nearest point of the cube of `cell` to p_M (p_M itself when inside the cube).
  PF_FIELD_INLINE Eigen::Vector3d closestPointOnCell(int32_t cell, const Eigen::Vector3d& p_M) const {
    const Eigen::Vector3d lo = origin_M_ + coords(cell).cast<double>() * resolution_m_;
    return p_M.cwiseMax(lo).cwiseMin(lo + Eigen::Vector3d::Constant(resolution_m_));
  }

  /// Nearest occupied cell to the centre of `cell` (kNone if the field has no obstacle).
  PF_FIELD_INLINE int32_t siteOf(int32_t cell) const {
    const int32_t v = site_[static_cast<std::size_t>(cell)];
    return v >= kNone ? v : cell;  // v <= -2: the cell itself is occupied (and v encodes its component)
  }
  /// Nearest occupied cell of the cell containing p_M (kNone outside the grid or no obstacle).
  int32_t siteAt(const Eigen::Vector3d& p_M) const;
  /// Same, with p_M clamped into the grid first (kNone only when there is no obstacle).
  int32_t siteAtClamped(const Eigen::Vector3d& p_M) const;
  /// Linear index of the grid cell nearest to p_M (clamped into the grid; the grid must not be empty).
  PF_FIELD_INLINE int32_t cellClamped(const Eigen::Vector3d& p_M) const {
    const Eigen::Vector3d f = (p_M - origin_M_) / resolution_m_;
    return index(Eigen::Vector3i(clampedFloor(f.x(), size_.x()), clampedFloor(f.y(), size_.y()),
                                 clampedFloor(f.z(), size_.z())));
  }
  /// Hints the CPU to fetch a cell's entry (queries interleave independent look-ups with this).
  void prefetch(int32_t cell) const { __builtin_prefetch(site_.data() + cell); }
  /// The occupied cell whose cube is nearest to p_M: the best of the sites of the 8 cells whose
  /// centres surround p_M, by exact point-to-cube distance. Within 0.37 voxel of the true nearest
  /// cube (exact in practice). Outside the grid the 8 cells are clamped to its border (the distance is
  /// then an upper bound). kNone without obstacles. dist_m receives the point-to-cube distance.
  int32_t nearestOccupied(const Eigen::Vector3d& p_M, double* dist_m) const;

  bool isOccupied(int32_t cell) const { return cell >= 0 && site_[static_cast<std::size_t>(cell)] <= kNone - 1; }
  /// Connected-component label of an occupied cell (stable for the static part; cells inserted
  /// later join the component of an occupied neighbour or start a new one; components are not merged).
  int32_t component(int32_t occupied_cell) const {
    if (occupied_cell < 0 || static_cast<std::size_t>(occupied_cell) >= site_.size()) return kNone;
    const int32_t v = site_[static_cast<std::size_t>(occupied_cell)];
    return v <= kNone - 1 ? -2 - v : kNone;
  }
  /// Every occupied cell, as linear indices.
  std::vector<int32_t> occupiedCells() const;

 private:
  /// floor(f) clamped into [0, n - 1] without a libm call (0 for NaN).
  PF_FIELD_INLINE static int clampedFloor(double f, int n) {
    if (!(f >= 0.0)) return 0;
    if (f >= static_cast<double>(n)) return n - 1;
    return static_cast<int>(f);  // f >= 0: truncation is floor
  }
  void setSize(const Eigen::Vector3i& size) {
    size_ = size;
    inv_nx_ = size.x() > 0 ? 1.0 / size.x() : 0.0;
    inv_nxy_ = size.x() > 0 && size.y() > 0 ? 1.0 / (static_cast<double>(size.x()) * size.y()) : 0.0;
  }
  void labelComponents(std::vector<int32_t>& parent);
  void transform();

  Eigen::Vector3d origin_M_ = Eigen::Vector3d::Zero();
  double resolution_m_ = 1.0;
  Eigen::Vector3i size_ = Eigen::Vector3i::Zero();
  double inv_nx_ = 0.0, inv_nxy_ = 0.0;  // reciprocals of size_.x() and size_.x() * size_.y() for coords()
  // Per cell: index of the nearest occupied cell, kNone, or for an occupied cell -2 - component label
  // (so that a query reads a contact's component with the same single look-up).
  std::vector<int32_t> site_;
  std::vector<int32_t> occupied_cells_;  // sorted linear indices (built part)
  std::vector<int32_t> occupied_label_;  // component label of occupied_cells_[i]
  std::unordered_map<int32_t, int32_t> extra_label_;  // cells inserted after build -> label
  int32_t next_label_ = 0;
  struct WaveItem {
    int32_t cell;
    Eigen::Vector3i c;
  };
  std::vector<WaveItem> wave_;  // insertOccupied's wavefront queue, kept between calls
};

}  // namespace pf_tracker
