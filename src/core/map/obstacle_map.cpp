#include "pf_tracker/core/map/obstacle_map.hpp"

#include "pf_tracker/core/util/validation.hpp"

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/distance.h>
#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace pf_tracker {
namespace {

constexpr double kEps = 1e-12;

Eigen::Vector3d safeNormal(const Eigen::Vector3d& v, const Eigen::Vector3d& fallback) {
  const double n = v.norm();
  return n > kEps ? Eigen::Vector3d(v / n) : fallback;
}

}  // namespace

double pointToShape(const Shape& s, const Eigen::Isometry3d& T_W_S, const Eigen::Vector3d& p_W, Eigen::Vector3d* q_W,
                    Eigen::Vector3d* n_W) {
  const Eigen::Vector3d p = T_W_S.inverse() * p_W;  // shape frame
  Eigen::Vector3d q, n;
  double d = 0.0;
  switch (s.type) {
    case Shape::Type::Sphere: {
      n = safeNormal(p, Eigen::Vector3d::UnitZ());
      q = n * s.size.x();
      d = p.norm() - s.size.x();
      break;
    }
    case Shape::Type::Box: {
      const Eigen::Vector3d h = 0.5 * s.size;
      const Eigen::Vector3d c = p.cwiseMax(-h).cwiseMin(h);
      if ((p - c).squaredNorm() > 0.0) {
        q = c;
        d = (p - c).norm();
        n = (p - c) / d;
      } else {  // inside: nearest face
        const Eigen::Vector3d gap = h - p.cwiseAbs();
        int axis = 0;
        gap.minCoeff(&axis);
        q = p;
        const double sign = p[axis] >= 0.0 ? 1.0 : -1.0;
        q[axis] = sign * h[axis];
        n = Eigen::Vector3d::Zero();
        n[axis] = sign;
        d = -gap[axis];
      }
      break;
    }
    case Shape::Type::Cylinder: {
      const double R = s.size.x(), H = 0.5 * s.size.y();
      const double rho = std::hypot(p.x(), p.y());
      const Eigen::Vector2d radial = rho > kEps ? Eigen::Vector2d(p.x() / rho, p.y() / rho) : Eigen::Vector2d(1.0, 0.0);
      if (rho > R || std::abs(p.z()) > H) {
        const double r = std::min(rho, R);
        q = Eigen::Vector3d(radial.x() * r, radial.y() * r, std::clamp(p.z(), -H, H));
        d = (p - q).norm();
        n = (p - q) / d;
      } else {
        const double gap_r = R - rho, gap_z = H - std::abs(p.z());
        if (gap_r < gap_z) {
          q = Eigen::Vector3d(radial.x() * R, radial.y() * R, p.z());
          n = Eigen::Vector3d(radial.x(), radial.y(), 0.0);
          d = -gap_r;
        } else {
          const double sign = p.z() >= 0.0 ? 1.0 : -1.0;
          q = Eigen::Vector3d(p.x(), p.y(), sign * H);
          n = Eigen::Vector3d(0.0, 0.0, sign);
          d = -gap_z;
        }
      }
      break;
    }
  }
  if (q_W) *q_W = T_W_S * q;
  if (n_W) *n_W = T_W_S.linear() * n;
  return d;
}

namespace {

std::shared_ptr<fcl::CollisionGeometryd> fclGeometry(const Shape& s) {
  switch (s.type) {
    case Shape::Type::Sphere: return std::make_shared<fcl::Sphered>(s.size.x());
    case Shape::Type::Box: return std::make_shared<fcl::Boxd>(s.size.x(), s.size.y(), s.size.z());
    case Shape::Type::Cylinder: return std::make_shared<fcl::Cylinderd>(s.size.x(), s.size.y());
  }
  return nullptr;
}

void validatePose(const std::string& field, const Eigen::Isometry3d& T) {
  requireFinite(field + ".position", Eigen::Vector3d(T.translation()));
  if (!T.linear().allFinite()) throw std::invalid_argument(field + ".orientation must be finite");
}

// "octomap:<layer>:c<component>[:<axis>][#<n>]" built with one allocation (per-query hot path).
// axis: -1 none, else 0..5 for +x -x +y -y +z -z; dup: 0 none, else the suffix "#<dup + 1>".
std::string octomapId(const std::string& layer, int32_t comp, int axis, int dup) {
  static const char kAxisName[6][2] = {{'+', 'x'}, {'-', 'x'}, {'+', 'y'}, {'-', 'y'}, {'+', 'z'}, {'-', 'z'}};
  char tail[40];
  char* w = tail;
  *w++ = ':';
  *w++ = 'c';
  w = std::to_chars(w, tail + sizeof tail, comp).ptr;
  if (axis >= 0) {
    *w++ = ':';
    *w++ = kAxisName[axis][0];
    *w++ = kAxisName[axis][1];
  }
  if (dup > 0) {
    *w++ = '#';
    w = std::to_chars(w, tail + sizeof tail, dup + 1).ptr;
  }
  const std::size_t tail_len = static_cast<std::size_t>(w - tail);
  std::string id(8 + layer.size() + tail_len, ':');
  char* o = &id[0];
  std::memcpy(o, "octomap:", 8);
  std::memcpy(o + 8, layer.data(), layer.size());
  std::memcpy(o + 8 + layer.size(), tail, tail_len);
  return id;
}

// Allocation-free checks for the per-tick query: the message-building validators (which name the
// field, so build strings) run only when a check fails, to throw their error.
bool poseFinite(const Eigen::Isometry3d& T) { return T.translation().allFinite() && T.linear().allFinite(); }
bool positive(double v) { return std::isfinite(v) && v > 0.0; }
bool shapeValid(const Shape& s) {
  switch (s.type) {
    case Shape::Type::Sphere: return positive(s.size.x());
    case Shape::Type::Box: return positive(s.size.x()) && positive(s.size.y()) && positive(s.size.z());
    case Shape::Type::Cylinder: return positive(s.size.x()) && positive(s.size.y());
  }
  return false;
}

}  // namespace

double shapeDistance(const Shape& a, const Eigen::Isometry3d& T_W_A, const Shape& b, const Eigen::Isometry3d& T_W_B,
                     Eigen::Vector3d* point_on_a_W, Eigen::Vector3d* point_on_b_W) {
  if (a.type == Shape::Type::Sphere) {
    Eigen::Vector3d q, n;
    const double d = pointToShape(b, T_W_B, T_W_A.translation(), &q, &n) - a.size.x();
    if (point_on_b_W) *point_on_b_W = q;
    if (point_on_a_W) *point_on_a_W = T_W_A.translation() - n * a.size.x();
    return d;
  }
  if (b.type == Shape::Type::Sphere) return shapeDistance(b, T_W_B, a, T_W_A, point_on_b_W, point_on_a_W);
  const auto ga = fclGeometry(a), gb = fclGeometry(b);
  fcl::DistanceRequestd request(true);
  request.enable_signed_distance = true;
  fcl::DistanceResultd result;
  fcl::distance(ga.get(), T_W_A, gb.get(), T_W_B, request, result);
  if (point_on_a_W) *point_on_a_W = result.nearest_points[0];
  if (point_on_b_W) *point_on_b_W = result.nearest_points[1];
  return result.min_distance;
}

std::shared_ptr<octomap::OcTree> readOctomapFile(const std::string& file) {
  {
    std::ifstream probe(file, std::ios::binary);
    if (!probe) throw std::runtime_error("octomap file '" + file + "' is missing or unreadable");
    if (probe.peek() == std::ifstream::traits_type::eof()) {
      throw std::runtime_error("octomap file '" + file + "' is empty");
    }
  }
  const bool binary = file.size() >= 3 && file.compare(file.size() - 3, 3, ".bt") == 0;
  if (binary) {
    auto tree = std::make_shared<octomap::OcTree>(0.1);
    std::ifstream in(file, std::ios::binary);
    if (!tree->readBinary(in) || tree->size() == 0) {
      throw std::runtime_error("octomap file '" + file + "' is not a readable binary OcTree (.bt)");
    }
    return tree;
  }
  std::unique_ptr<octomap::AbstractOcTree> abstract(octomap::AbstractOcTree::read(file));
  if (!abstract) throw std::runtime_error("octomap file '" + file + "' is not a readable OctoMap (.ot)");
  auto* tree = dynamic_cast<octomap::OcTree*>(abstract.get());
  if (!tree) {
    throw std::runtime_error("octomap file '" + file + "' holds a " + abstract->getTreeType() +
                             ", not an occupancy OcTree");
  }
  abstract.release();
  return std::shared_ptr<octomap::OcTree>(tree);
}

ObstacleMap::ObstacleMap(const MapQueryConfig& config) : config_(config) { config_.validate(); }
ObstacleMap::~ObstacleMap() = default;
ObstacleMap::ObstacleMap(ObstacleMap&&) noexcept = default;
ObstacleMap& ObstacleMap::operator=(ObstacleMap&&) noexcept = default;

ObstacleMap ObstacleMap::fromConfig(const MapConfig& config) {
  config.validate();
  ObstacleMap map(config.query);
  for (const auto& src : config.octomaps) map.loadOctomap(src.file, src.name, src.T_W_M);
  for (const auto& p : config.primitives) map.addPrimitive(p);
  return map;
}

ObstacleMap::Layer* ObstacleMap::findLayer(const std::string& name) {
  for (auto& l : layers_) {
    if (l.name == name) return &l;
  }
  return nullptr;
}

void ObstacleMap::loadOctomap(const std::string& file, const std::string& name, const Eigen::Isometry3d& T_W_M) {
  addOctree(readOctomapFile(file), name, T_W_M);
  findLayer(name)->file = file;
}

void ObstacleMap::addOctree(std::shared_ptr<octomap::OcTree> tree, const std::string& name,
                            const Eigen::Isometry3d& T_W_M) {
  if (!tree) throw std::invalid_argument("octomap layer '" + name + "': null tree");
  if (name.empty()) throw std::invalid_argument("octomap layer name must not be empty");
  validatePose("octomap layer '" + name + "'.pose", T_W_M);
  Layer layer;
  layer.name = name;
  layer.T_W_M = T_W_M;
  layer.T_M_W = T_W_M.inverse();
  layer.tree = std::move(tree);
  layer.field.buildFromOctree(*layer.tree, config_.field_padding_m);
  if (Layer* old = findLayer(name)) {
    *old = std::move(layer);
  } else {
    layers_.push_back(std::move(layer));
  }
}

void ObstacleMap::addEmptyLayer(const std::string& name, const Eigen::Isometry3d& T_W_M, const Eigen::Vector3d& min_M,
                                const Eigen::Vector3d& max_M, double resolution_m) {
  requirePositive("empty layer resolution_m", resolution_m);
  requireFinite("empty layer min_M", min_M);
  requireFinite("empty layer max_M", max_M);
  if ((max_M.array() <= min_M.array()).any()) throw std::invalid_argument("empty layer: max_M must exceed min_M");
  validatePose("empty layer '" + name + "'.pose", T_W_M);
  Layer layer;
  layer.name = name;
  layer.T_W_M = T_W_M;
  layer.T_M_W = T_W_M.inverse();
  layer.tree = std::make_shared<octomap::OcTree>(resolution_m);
  // Align the grid with the tree's voxels so that inserted points land in the same cells.
  const octomap::OcTreeKey kmin = layer.tree->coordToKey(min_M.x(), min_M.y(), min_M.z());
  const octomap::OcTreeKey kmax = layer.tree->coordToKey(max_M.x(), max_M.y(), max_M.z());
  const double center = static_cast<double>(1u << (layer.tree->getTreeDepth() - 1));
  const Eigen::Vector3d origin((kmin[0] - center) * resolution_m, (kmin[1] - center) * resolution_m,
                               (kmin[2] - center) * resolution_m);
  const Eigen::Vector3i size(kmax[0] - kmin[0] + 1, kmax[1] - kmin[1] + 1, kmax[2] - kmin[2] + 1);
  layer.field.build(origin, resolution_m, size, {});
  if (Layer* old = findLayer(name)) {
    *old = std::move(layer);
  } else {
    layers_.push_back(std::move(layer));
  }
}

bool ObstacleMap::removeLayer(const std::string& name) {
  const auto it = std::find_if(layers_.begin(), layers_.end(), [&](const Layer& l) { return l.name == name; });
  if (it == layers_.end()) return false;
  layers_.erase(it);
  return true;
}

std::size_t ObstacleMap::insertPointCloud(const std::vector<Eigen::Vector3d>& points_W) {
  std::vector<std::vector<Eigen::Vector3i>> cells(layers_.size());
  std::size_t rejected = 0;
  for (const auto& p_W : points_W) {
    bool done = false;
    for (std::size_t i = 0; i < layers_.size() && !done && p_W.allFinite(); ++i) {
      const Eigen::Vector3d p_M = layers_[i].T_M_W * p_W;
      const Eigen::Vector3i c = layers_[i].field.coordsAt(p_M);
      if (layers_[i].field.cellCount() == 0 || !layers_[i].field.inside(c)) continue;
      // An inserted point is a certain obstacle, in the tree as in the field (a single log-odds hit
      // would leave a known-free node free).
      layers_[i].tree->setNodeValue(octomap::point3d(p_M.x(), p_M.y(), p_M.z()),
                                    layers_[i].tree->getClampingThresMaxLog());
      cells[i].push_back(c);
      done = true;
    }
    if (!done) ++rejected;
  }
  for (std::size_t i = 0; i < layers_.size(); ++i) {
    if (!cells[i].empty()) layers_[i].field.insertOccupied(cells[i], config_.max_range_m);
  }
  return rejected;
}

void ObstacleMap::addPrimitive(const PrimitiveObstacle& primitive) {
  primitive.validate();
  if (primitives_.count(primitive.id)) {
    throw std::invalid_argument("primitive id '" + primitive.id + "' is already in use");
  }
  primitives_.emplace(primitive.id, primitive);
}

void ObstacleMap::movePrimitive(const std::string& id, const Eigen::Isometry3d& T_W_O,
                                const Eigen::Vector3d& velocity_W) {
  const auto it = primitives_.find(id);
  if (it == primitives_.end()) throw std::out_of_range("no primitive obstacle with id '" + id + "'");
  PrimitiveObstacle moved = it->second;
  moved.T_W_O = T_W_O;
  moved.velocity_W = velocity_W;
  moved.validate();
  it->second = moved;
}

bool ObstacleMap::removePrimitive(const std::string& id) { return primitives_.erase(id) > 0; }

void ObstacleMap::setBody(const MovingBody& body) {
  if (body.name.empty()) throw std::invalid_argument("moving body name must not be empty");
  const std::string f = "body '" + body.name + "'";
  body.shape.validate(f + ".shape");
  validatePose(f + ".pose", body.T_W_B);
  requireFinite(f + ".velocity", body.velocity_W);
  bodies_[body.name] = body;
}

bool ObstacleMap::removeBody(const std::string& name) { return bodies_.erase(name) > 0; }

void ObstacleMap::setBodies(const std::vector<MovingBody>& bodies) {
  std::map<std::string, MovingBody> old;
  old.swap(bodies_);
  try {
    for (const auto& b : bodies) setBody(b);
  } catch (...) {
    bodies_.swap(old);
    throw;
  }
}

std::vector<ObstacleInfo> ObstacleMap::query(const Eigen::Isometry3d& T_W_D, const Shape& hull,
                                             double influence_radius_m, const std::string& exclude_body) const {
  if (!poseFinite(T_W_D)) validatePose("query drone pose", T_W_D);
  if (!shapeValid(hull)) hull.validate("query hull");
  if (!(std::isfinite(influence_radius_m) && influence_radius_m >= 0.0)) {
    requireNonNegative("query influence_radius_m", influence_radius_m);
  }
  std::vector<ObstacleInfo> out;
  out.reserve(8);
  const Eigen::Vector3d p_W = T_W_D.translation();
  const double hull_r = hull.boundingRadius();
  const double range_m = std::min(config_.max_range_m, influence_radius_m + hull_r);
  for (const auto& layer : layers_) queryLayer(layer, T_W_D, hull, range_m, influence_radius_m, &out);

  auto addShape = [&](const std::string& id, ObstacleInfo::Source src, const Shape& s, const Eigen::Isometry3d& T,
                      const Eigen::Vector3d& v) {
    // Cheap reject on bounding spheres before the exact distance.
    if ((T.translation() - p_W).norm() - s.boundingRadius() - hull_r > influence_radius_m) return;
    ObstacleInfo o;
    Eigen::Vector3d on_hull, on_obstacle;
    o.clearance_m = shapeDistance(hull, T_W_D, s, T, &on_hull, &on_obstacle);
    if (o.clearance_m > influence_radius_m) return;
    o.id = id;
    o.source = src;
    o.nearest_point_W = on_obstacle;
    o.velocity_W = v;
    if (hull.type == Shape::Type::Sphere) {
      Eigen::Vector3d n;
      pointToShape(s, T, p_W, nullptr, &n);
      o.normal_W = n;
    } else {
      o.normal_W = safeNormal(on_hull - on_obstacle, safeNormal(p_W - T.translation(), Eigen::Vector3d::UnitZ()));
    }
    out.push_back(o);
  };
  for (const auto& kv : primitives_) {
    addShape(kv.first, ObstacleInfo::Source::Primitive, kv.second.shape, kv.second.T_W_O, kv.second.velocity_W);
  }
  for (const auto& kv : bodies_) {
    if (kv.first == exclude_body) continue;
    addShape("body:" + kv.first, ObstacleInfo::Source::Body, kv.second.shape, kv.second.T_W_B, kv.second.velocity_W);
  }
  const auto nearer = [](const ObstacleInfo& a, const ObstacleInfo& b) { return a.clearance_m < b.clearance_m; };
  if (!std::is_sorted(out.begin(), out.end(), nearer)) std::sort(out.begin(), out.end(), nearer);
  if (out.size() > static_cast<std::size_t>(config_.max_obstacles)) out.resize(config_.max_obstacles);
  return out;
}

void ObstacleMap::queryLayer(const Layer& layer, const Eigen::Isometry3d& T_W_D, const Shape& hull, double range_m,
                             double influence_radius_m, std::vector<ObstacleInfo>* out) const {
  const DistanceField& f = layer.field;
  if (!f.hasObstacles()) return;
  const Eigen::Vector3d p = layer.T_M_W * T_W_D.translation();  // map frame
  double d0 = 0.0;
  const int32_t s0 = f.nearestOccupied(p, &d0);
  if (s0 == DistanceField::kNone || d0 > range_m) return;

  struct Candidate {
    int32_t site;
    double dist;
    Eigen::Vector3d point, normal;  // map frame
  };
  auto makeCandidate = [&](int32_t s, double d) {
    const Eigen::Vector3d q = f.closestPointOnCell(s, p);
    const Eigen::Vector3d pq = p - q;
    const double n = pq.norm();  // the fallback (p inside the cube) is computed only when needed
    return Candidate{s, d, q,
                     n > kEps ? Eigen::Vector3d(pq / n)
                              : safeNormal(p - f.cellCenter(s), Eigen::Vector3d::UnitZ())};
  };
  // At most the nearest plus one per probe: a fixed array, no allocation per query.
  constexpr int kMaxCands = 6;
  Candidate cands[kMaxCands];
  int n_cands = 0;
  cands[n_cands++] = makeCandidate(s0, d0);

  // Probe for other obstacles: sphere-trace along the direction away from the nearest one and along
  // the six map axes, then slide each hit to the local foot point (nearest point of that surface) by
  // repeated nearest-site look-ups at the midpoint between the drone and the hit.
  const double res = f.resolution();
  const Eigen::Vector3d n0 = cands[0].normal;
  // Directions: away from the nearest obstacle, and the four tangents to it (a wall's neighbours: the
  // floor, the ceiling, the facing wall, a corner).
  const Eigen::Vector3d t1 = n0.unitOrthogonal(), t2 = n0.cross(t1);
  const Eigen::Vector3d dirs[5] = {n0, t1, -t1, t2, -t2};
  // The five probes are advanced in lock-step, prefetching each round's cells first, so that their
  // (independent, cache-missing) look-ups overlap in memory instead of queueing one after the other.
  // Each probe runs its own trace (up to kTraceSteps look-ups) and then its slide (up to kSlideSteps)
  // without waiting for the other probes' traces: the query costs max(trace + slide) rounds of memory
  // latency instead of max(trace) + max(slide), with the same result per probe.
  constexpr int kTraceSteps = 6;
  constexpr int kSlideSteps = 4;
  constexpr int kProbes = 5;
  enum class Phase { Trace, Slide, Done };
  struct Probe {
    double t;
    int32_t cell = DistanceField::kNone, site = DistanceField::kNone;
    int steps = 0;  // look-ups of the current phase
    Phase phase = Phase::Trace;
    bool reached = false;
  };
  // During the probes the only candidate is the nearest contact.
  const int32_t site0 = cands[0].site;
  f.prefetch(site0);  // its component is read by the clustering
  const auto endTrace = [&](Probe& pr) {
    pr.steps = 0;
    pr.phase = pr.reached && pr.site != DistanceField::kNone && pr.site != site0 ? Phase::Slide : Phase::Done;
    if (pr.phase == Phase::Slide) f.prefetch(pr.site);
  };
  Probe probes[kProbes];
  for (auto& pr : probes) pr.t = std::max(d0, res);
  for (;;) {
    bool any = false;
    for (int i = 0; i < kProbes; ++i) {
      Probe& pr = probes[i];
      if (pr.phase == Phase::Trace && pr.t > range_m) endTrace(pr);  // left the range: nothing that way
      if (pr.phase == Phase::Done) continue;
      pr.cell = pr.phase == Phase::Trace ? f.cellClamped(p + pr.t * dirs[i])
                                         : f.cellClamped(0.5 * (p + f.cellCenter(pr.site)));
      f.prefetch(pr.cell);
      any = true;
    }
    if (!any) break;
    for (int i = 0; i < kProbes; ++i) {
      Probe& pr = probes[i];
      if (pr.phase == Phase::Trace) {
        pr.site = f.siteOf(pr.cell);
        ++pr.steps;
        if (pr.site == DistanceField::kNone) {
          endTrace(pr);
          continue;
        }
        pr.reached = true;  // also when the step budget runs out inside the range (grazing rays)
        const double dc = (p + pr.t * dirs[i] - f.cellCenter(pr.site)).norm();
        if (dc < 1.5 * res) {
          endTrace(pr);
        } else {
          pr.t += dc;
          if (pr.steps == kTraceSteps) endTrace(pr);
        }
      } else if (pr.phase == Phase::Slide) {
        // Slide the hit toward its foot point: the nearest voxel of the midpoint between drone and hit.
        const int32_t s2 = f.siteOf(pr.cell);
        ++pr.steps;
        if (s2 == pr.site || s2 == DistanceField::kNone) {
          pr.phase = Phase::Done;
        } else {
          pr.site = s2;
          f.prefetch(s2);
          if (pr.steps == kSlideSteps) pr.phase = Phase::Done;
        }
      }
    }
  }
  const auto known = [&](int32_t site) {
    for (int i = 0; i < n_cands; ++i)
      if (cands[i].site == site) return true;
    return false;
  };
  for (const auto& pr : probes) {
    if (!pr.reached || pr.site == DistanceField::kNone || known(pr.site)) continue;
    const double d = (f.closestPointOnCell(pr.site, p) - p).norm();
    if (d <= range_m && n_cands < kMaxCands) cands[n_cands++] = makeCandidate(pr.site, d);
  }
  // The clustering below reads each contact's component (its own cell, elsewhere in memory): fetch
  // them all at once so that the misses overlap.
  for (int i = 0; i < n_cands; ++i) f.prefetch(cands[i].site);
  // Insertion sort by distance (at most six, stable).
  for (int i = 1; i < n_cands; ++i) {
    for (int k = i; k > 0 && cands[k].dist < cands[k - 1].dist; --k) std::swap(cands[k], cands[k - 1]);
  }

  // Non-maximum suppression: a contact of the same connected component whose normal is within the
  // separation angle of a nearer accepted contact belongs to the same obstacle.
  const double cos_sep = std::cos(config_.separation_angle_deg * M_PI / 180.0);
  struct Accepted {
    const Candidate* cand;
    int32_t comp;
    int axis;  // id suffix: -1 none, else 0..5 (+x -x +y -y +z -z)
  };
  Accepted accepted[kMaxCands];
  int n_accepted = 0;
  for (int ci = 0; ci < n_cands; ++ci) {
    const Candidate& c = cands[ci];
    const int32_t comp = f.component(c.site);
    bool same = false;
    for (int a = 0; a < n_accepted && !same; ++a) {
      same = accepted[a].cand->normal.dot(c.normal) > cos_sep && accepted[a].comp == comp;
    }
    if (same) continue;
    ObstacleInfo o;
    o.source = ObstacleInfo::Source::Octomap;
    o.nearest_point_W = layer.T_W_M * c.point;
    o.normal_W = layer.T_W_M.linear() * c.normal;
    int axis = -1;
    if (n_accepted > 0) {  // the nearest contact of a component is "c<k>", further ones get an axis
      int ax = 0;
      o.normal_W.cwiseAbs().maxCoeff(&ax);
      axis = 2 * ax + (o.normal_W[ax] >= 0.0 ? 0 : 1);
    }
    int dup = 0;
    for (int a = 0; a < n_accepted; ++a) dup += accepted[a].comp == comp && accepted[a].axis == axis;
    accepted[n_accepted++] = Accepted{&c, comp, axis};
    o.id = octomapId(layer.name, comp, axis, dup);
    if (hull.type == Shape::Type::Sphere) {
      o.clearance_m = c.dist - hull.size.x();
    } else {
      // Exact hull-to-voxel distance for the contact voxel (the contact is chosen by centre distance).
      const Eigen::Isometry3d T_W_V =
          layer.T_W_M * Eigen::Translation3d(f.cellCenter(c.site)) * Eigen::Isometry3d::Identity();
      Eigen::Vector3d on_hull, on_voxel;
      o.clearance_m = shapeDistance(hull, T_W_D, Shape::box(res, res, res), T_W_V, &on_hull, &on_voxel);
      o.nearest_point_W = on_voxel;
    }
    if (o.clearance_m <= influence_radius_m) out->push_back(std::move(o));
  }
}

bool ObstacleMap::nearestVoxel(const Eigen::Vector3d& p_W, ObstacleInfo* out) const {
  bool found = false;
  for (const auto& layer : layers_) {
    const Eigen::Vector3d p = layer.T_M_W * p_W;
    double d = 0.0;
    const int32_t s = layer.field.nearestOccupied(p, &d);
    if (s == DistanceField::kNone || (found && d >= out->clearance_m)) continue;
    found = true;
    const Eigen::Vector3d q = layer.field.closestPointOnCell(s, p);
    out->source = ObstacleInfo::Source::Octomap;
    out->id = octomapId(layer.name, layer.field.component(s), -1, 0);
    out->clearance_m = d;
    out->nearest_point_W = layer.T_W_M * q;
    out->normal_W = layer.T_W_M.linear() * safeNormal(p - q, safeNormal(p - layer.field.cellCenter(s), Eigen::Vector3d::UnitZ()));
    out->velocity_W.setZero();
  }
  return found;
}

void ObstacleMap::occupiedVoxels(std::vector<Eigen::Vector3d>* centers_W, std::vector<double>* resolution_m) const {
  centers_W->clear();
  resolution_m->clear();
  for (const auto& layer : layers_) {
    for (const int32_t c : layer.field.occupiedCells()) {
      centers_W->push_back(layer.T_W_M * layer.field.cellCenter(c));
      resolution_m->push_back(layer.field.resolution());
    }
  }
}

void checkPrimitivePlausible(const PrimitiveObstacle& p, const std::map<std::string, Eigen::Vector3d>& drones_W,
                             double hull_radius_m, double max_extent_m) {
  p.validate();
  const double extent = 2.0 * p.shape.boundingRadius();
  if (extent > max_extent_m) {
    throw std::invalid_argument("obstacle '" + p.id + "' is " + std::to_string(extent) +
                                " m across, more than the map allows (" + std::to_string(max_extent_m) + " m)");
  }
  ObstacleMap alone;
  alone.addPrimitive(p);
  for (const auto& [name, position_W] : drones_W) {
    const auto hits = alone.query(Eigen::Isometry3d(Eigen::Translation3d(position_W)), Shape::sphere(hull_radius_m),
                                  0.0);
    if (!hits.empty() && hits.front().clearance_m < 0.0) {
      throw std::invalid_argument("obstacle '" + p.id + "' would contain drone '" + name + "' (hull clearance " +
                                  std::to_string(hits.front().clearance_m) + " m): not added");
    }
  }
}

}  // namespace pf_tracker
