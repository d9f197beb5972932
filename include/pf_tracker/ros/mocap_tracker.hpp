// The message-level logic of MocapNodelet, without publishers or subscribers so that the benchmark and
// tests drive exactly the code the nodelet runs: tf2_msgs/TFMessage or PoseStamped in, filtered
// Odometry / BodyArray / diagnostics out. One BodyFilter per configured body.
#pragma once

#include <diagnostic_updater/DiagnosticStatusWrapper.h>
#include <geometry_msgs/PoseStamped.h>
#include <nav_msgs/Odometry.h>
#include <tf2_msgs/TFMessage.h>

#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "pf_tracker/BodyArray.h"
#include "pf_tracker/ros/mocap_conversions.hpp"

namespace pf_tracker {

class MocapTracker {
 public:
  struct Body {
    BodyConfig cfg;
    BodyFilter filter;
    RateEstimator rate;
    SampleCounters counters;
    std::uint64_t foreign_parent = 0;  // samples of this frame with a parent other than the world frame
    bool is_static = false;            // seen on /tf_static: fixed pose, never stale
    bool was_usable = false;           // for edge detection in usabilityChanges()
  };

  /// Throws std::invalid_argument for an empty world frame or an invalid filter configuration.
  MocapTracker(const std::vector<BodyConfig>& bodies, const BodyFilterConfig& filter, std::string world_frame)
      : world_frame_(stripSlash(world_frame)) {
    if (world_frame_.empty()) throw std::invalid_argument("world_frame must not be empty");
    for (const auto& b : bodies) {
      by_frame_[stripSlash(b.frame)] = bodies_.size();
      bodies_.push_back(Body{b, BodyFilter(filter), RateEstimator(), SampleCounters()});
    }
  }

  /// Feeds every transform world -> <configured frame> of a TFMessage, each at its own stamp, once.
  /// Returns the indices of bodies whose odometry should be published now (usable after this sample).
  std::vector<std::size_t> addTransforms(const tf2_msgs::TFMessage& m, double now_s, bool is_static) {
    std::vector<std::size_t> updated;
    for (const auto& t : m.transforms) {
      const auto it = by_frame_.find(stripSlash(t.child_frame_id));
      if (it == by_frame_.end()) continue;
      Body& b = bodies_[it->second];
      if (stripSlash(t.header.frame_id) != world_frame_) {
        ++b.foreign_parent;
        continue;
      }
      if (is_static) b.is_static = true;
      if (add(b, t.header.stamp.toSec(), toEigen(t.transform.translation), toEigen(t.transform.rotation), now_s)) {
        updated.push_back(it->second);
      }
    }
    return updated;
  }

  /// Feeds a PoseStamped for body i. Returns true if its odometry should be published now.
  /// A frame_id other than the world frame is counted as foreign and ignored.
  bool addPose(std::size_t i, const geometry_msgs::PoseStamped& m, double now_s) {
    Body& b = bodies_.at(i);
    if (stripSlash(m.header.frame_id) != world_frame_) {
      ++b.foreign_parent;
      return false;
    }
    return add(b, m.header.stamp.toSec(), toEigen(m.pose.position), toEigen(m.pose.orientation), now_s);
  }

  /// Usable = fresh and warmed up (or static). Exactly the bodies whose odometry is being published.
  bool usable(std::size_t i, double now_s) const {
    const Body& b = bodies_.at(i);
    return b.is_static ? b.filter.initialized() : b.filter.valid(now_s);
  }

  /// Odometry of body i at its newest stamp (static bodies: stamped now_s, so their age stays 0).
  nav_msgs::Odometry odometry(std::size_t i, double now_s) const {
    const Body& b = bodies_.at(i);
    BodyEstimate e = b.filter.estimate();
    if (b.is_static) {
      e.stamp_s = now_s;
      e.velocity_W.setZero();
      e.yaw_rate_radps = 0.0;
    }
    return toOdometry(e, world_frame_);
  }

  /// Every configured body, with stale = !usable.
  BodyArray array(double now_s) const {
    BodyArray a;
    a.header.stamp.fromSec(now_s);
    a.header.frame_id = world_frame_;
    for (std::size_t i = 0; i < bodies_.size(); ++i) {
      a.bodies.push_back(toBodyState(bodies_[i].cfg, bodies_[i].filter, now_s, usable(i, now_s), world_frame_));
      if (bodies_[i].is_static) {
        a.bodies.back().age_s = 0.0;
        a.bodies.back().header.stamp.fromSec(now_s);
      }
    }
    return a;
  }

  /// Bodies whose usability changed since the previous call: (index, now usable).
  std::vector<std::pair<std::size_t, bool>> usabilityChanges(double now_s) {
    std::vector<std::pair<std::size_t, bool>> out;
    for (std::size_t i = 0; i < bodies_.size(); ++i) {
      const bool u = usable(i, now_s);
      if (u != bodies_[i].was_usable) out.emplace_back(i, u);
      bodies_[i].was_usable = u;
    }
    return out;
  }

  /// Diagnostics of body i: OK usable, WARN warming up, ERROR stale or never seen.
  void diagnose(std::size_t i, double now_s, diagnostic_updater::DiagnosticStatusWrapper& s) const {
    using diagnostic_msgs::DiagnosticStatus;
    const Body& b = bodies_.at(i);
    if (!b.filter.initialized()) {
      s.summaryf(DiagnosticStatus::ERROR, "no samples of frame '%s' from parent '%s'", b.cfg.frame.c_str(),
                 world_frame_.c_str());
    } else if (usable(i, now_s)) {
      s.summary(DiagnosticStatus::OK, b.is_static ? "static (tf_static)" : "tracking");
    } else if (b.filter.stale(now_s)) {
      s.summaryf(DiagnosticStatus::ERROR, "stale: newest sample %.3f s old", b.filter.age(now_s));
    } else {
      s.summary(DiagnosticStatus::WARN, "warming up after (re)initialisation");
    }
    s.add("frame", b.cfg.frame);
    s.add("role", toString(b.cfg.role));
    s.addf("rate [Hz]", "%.1f", b.filter.stale(now_s) ? 0.0 : b.rate.rateHz());
    s.addf("age [s]", "%.4f", b.filter.initialized() ? b.filter.age(now_s) : -1.0);
    s.add("accepted", b.counters.accepted);
    s.add("(re)initialised", b.counters.initialized);
    s.add("rejected jumps", b.counters.jump);
    s.add("duplicate stamps", b.counters.duplicate);
    s.add("out-of-order stamps", b.counters.out_of_order);
    s.add("invalid samples", b.counters.invalid);
    s.add("foreign parent frame", b.foreign_parent);
  }

  std::size_t size() const { return bodies_.size(); }
  const Body& body(std::size_t i) const { return bodies_.at(i); }
  const std::string& worldFrame() const { return world_frame_; }

 private:
  bool add(Body& b, double stamp_s, const Eigen::Vector3d& p, const Eigen::Quaterniond& q, double now_s) {
    const SampleStatus st = b.filter.update(stamp_s, p, q);
    b.counters.count(st);
    if (st != SampleStatus::kAccepted && st != SampleStatus::kInitialized) return false;
    if (st == SampleStatus::kInitialized) b.rate.clear();  // a gap is not part of the rate
    b.rate.add(stamp_s);
    return b.is_static ? true : b.filter.valid(now_s);
  }

  std::string world_frame_;
  std::vector<Body> bodies_;
  std::unordered_map<std::string, std::size_t> by_frame_;
};

}  // namespace pf_tracker
