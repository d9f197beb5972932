// libFuzzer harness: sequences of what the services and topics hand the core, with any bytes in every
// field (NaN, Inf, huge, empty and garbage strings):
//  - the map's add/move/remove obstacle services, exactly as ObstacleMapNodelet runs them
//    (Shape::fromName, the pose check, checkPrimitivePlausible, then the map), and queries;
//  - the controller's set_mode / check_mode (parseModeRequest) between fuzzed odometry, target,
//    obstacles and navdata, and its steps.
// Allowed failures: std::invalid_argument and std::out_of_range (the services answer them as errors).
// Invariants, else a finding: every obstacle a finite query returns is finite with a unit normal, and
// every command the controller computes is finite and within [-1, 1] (a drone never receives a command
// computed from invalid data).
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <optional>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "pf_tracker/core/control/controller_core.hpp"
#include "pf_tracker/core/control/field_config.hpp"
#include "pf_tracker/core/map/map_config.hpp"
#include "pf_tracker/core/map/obstacle_map.hpp"

using namespace pf_tracker;

namespace {

[[noreturn]] void finding(const char* what) {
  std::fprintf(stderr, "finding: %s\n", what);
  __builtin_trap();
}

double anyDouble(FuzzedDataProvider& in) {
  switch (in.ConsumeIntegralInRange<int>(0, 3)) {
    case 0: return in.ConsumeFloatingPointInRange<double>(-20.0, 20.0);  // plausible
    case 1: {                                                             // any bit pattern
      std::uint64_t bits = in.ConsumeIntegral<std::uint64_t>();
      double d;
      std::memcpy(&d, &bits, sizeof d);
      return d;
    }
    case 2: return in.ConsumeBool() ? std::nan("") : (in.ConsumeBool() ? 1e300 : -INFINITY);
    default: return in.ConsumeFloatingPoint<double>();
  }
}

Eigen::Vector3d anyVector(FuzzedDataProvider& in) { return {anyDouble(in), anyDouble(in), anyDouble(in)}; }

std::string anyName(FuzzedDataProvider& in) {
  static const char* kShapes[] = {"sphere", "box", "cylinder", "", "Box", "cone"};
  return in.ConsumeBool() ? kShapes[in.ConsumeIntegralInRange<int>(0, 5)] : in.ConsumeRandomLengthString(12);
}

/// The pose check of the map nodelet's services (ros/obstacle_map_conversions.hpp toIsometry).
Eigen::Isometry3d poseFrom(const Eigen::Vector3d& t, const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in;
  if (!t.allFinite() || !q.coeffs().allFinite()) throw std::invalid_argument("pose must be finite");
  if (q.norm() < 1e-9) q = Eigen::Quaterniond::Identity();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = t;
  return T;
}

template <typename F>
void service(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument&) {
  } catch (const std::out_of_range&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "a service threw something else: %s\n", e.what());
    __builtin_trap();
  }
}

void mapRequests(FuzzedDataProvider& in) {
  ObstacleMap map;
  const std::map<std::string, Eigen::Vector3d> drones{{"drone1", Eigen::Vector3d(0.0, 0.0, 1.0)}};
  const Shape hull = Shape::sphere(0.3);
  for (int op = 0; op < 8 && in.remaining_bytes() > 0; ++op) {
    switch (in.ConsumeIntegralInRange<int>(0, 3)) {
      case 0:  // add_obstacle
        service([&] {
          PrimitiveObstacle p;
          p.id = in.ConsumeRandomLengthString(8);
          std::vector<double> dims(in.ConsumeIntegralInRange<int>(0, 4));
          for (double& d : dims) d = anyDouble(in);
          p.shape = Shape::fromName(anyName(in), dims, "shape");
          p.T_W_O = poseFrom(anyVector(in), Eigen::Quaterniond(anyDouble(in), anyDouble(in), anyDouble(in), anyDouble(in)));
          p.velocity_W = anyVector(in);
          checkPrimitivePlausible(p, drones, 0.3, 30.0);
          map.addPrimitive(p);
        });
        break;
      case 1:  // move_obstacle
        service([&] {
          const std::string id = in.ConsumeRandomLengthString(8);
          map.movePrimitive(id, poseFrom(anyVector(in), Eigen::Quaterniond::Identity()), anyVector(in));
        });
        break;
      case 2:  // remove_obstacle
        map.removePrimitive(in.ConsumeRandomLengthString(8));
        break;
      default: {  // what the controllers ask
        const Eigen::Vector3d at(in.ConsumeFloatingPointInRange<double>(-10, 10),
                                 in.ConsumeFloatingPointInRange<double>(-10, 10),
                                 in.ConsumeFloatingPointInRange<double>(0, 3));
        Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
        T.translation() = at;
        std::vector<ObstacleInfo> found;
        service([&] { found = map.query(T, hull, in.ConsumeFloatingPointInRange<double>(0.0, 5.0)); });
        for (const ObstacleInfo& o : found) {
          if (!std::isfinite(o.clearance_m) || !o.nearest_point_W.allFinite() || !o.velocity_W.allFinite() ||
              std::abs(o.normal_W.norm() - 1.0) > 1e-6) {
            finding("a finite query returned a non-finite obstacle");
          }
        }
      }
    }
  }
}

void controllerRequests(FuzzedDataProvider& in) {
  ControllerConfig c;
  c.name = "drone1";
  c.field = recommendedFieldConfig(c.mapping.kind);
  c.geofence.min_W = Eigen::Vector3d(-6.0, -4.0, 0.0);
  c.geofence.max_W = Eigen::Vector3d(6.0, 4.0, 3.0);
  ControllerCore core(c);
  double t = 100.0;
  for (int op = 0; op < 24 && in.remaining_bytes() > 0; ++op) {
    t += in.ConsumeFloatingPointInRange<double>(0.0, 0.2);
    switch (in.ConsumeIntegralInRange<int>(0, 5)) {
      case 0: {
        DroneState d;
        d.position_W = anyVector(in);
        d.velocity_W = anyVector(in);
        d.yaw_rad = anyDouble(in);
        core.setOwnState(d, in.ConsumeBool() ? t : anyDouble(in));
        break;
      }
      case 1: {
        TargetState s;
        s.position_W = anyVector(in);
        s.velocity_W = anyVector(in);
        core.setTarget(s, in.ConsumeBool() ? t : anyDouble(in));
        break;
      }
      case 2: {
        std::vector<ObstacleSample> obstacles(in.ConsumeIntegralInRange<int>(0, 3));
        for (ObstacleSample& o : obstacles) {
          o.id = in.ConsumeRandomLengthString(6);
          o.kind = static_cast<ObstacleKind>(in.ConsumeIntegralInRange<int>(0, 2));
          o.center_W = anyVector(in);
          o.clearance_m = anyDouble(in);
          o.normal_W = anyVector(in);
          o.nearest_point_W = anyVector(in);
          o.velocity_W = anyVector(in);
        }
        core.setObstacles(obstacles, t);
        break;
      }
      case 3:
        core.setNavdata(anyDouble(in), static_cast<FlightState>(in.ConsumeIntegralInRange<int>(0, 6)), t);
        core.setNavdataVelocity(Eigen::Vector2d(anyDouble(in), anyDouble(in)), t);
        break;
      case 4: {  // set_mode / check_mode with any text
        const std::optional<ModeRequest> r = parseModeRequest(in.ConsumeRandomLengthString(10));
        if (r) {
          if (in.ConsumeBool()) core.check(*r, t); else core.request(*r, t);
        }
        break;
      }
      default: {
        ControlStep s;
        service([&] { s = core.step(t, in.ConsumeBool()); });
        const CommandFractions& f = s.mapping.command;
        for (double v : {f.linear_x, f.linear_y, f.linear_z, f.angular_z}) {
          if (!std::isfinite(v) || std::abs(v) > 1.0) finding("a computed command is not finite or beyond [-1, 1]");
        }
        if (!s.computed && !f.isHover() && !s.navdata_brake) finding("a command was sent that was not computed");
      }
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  if (in.ConsumeBool()) mapRequests(in); else controllerRequests(in);
  return 0;
}
