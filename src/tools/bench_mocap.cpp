// bench_mocap: cost of the motion-capture path, against baselines measured in the same run.
//  1. BodyFilter::update per sample vs a plain finite-difference velocity estimator (same samples).
//  2. tf arrival -> odom ready: deserialise a TFMessage of 5 bodies (what roscpp does on arrival), run
//     MocapNodelet's MocapTracker, build and serialise each Odometry and the BodyArray (what publish()
//     does for a remote subscriber). Baseline: a relay that deserialises the same TFMessage and
//     serialises one Odometry per transform without filtering.
// Prints per-sample / per-message times and ratios. Needs no ROS master.
#include <ros/serialization.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

#include "pf_tracker/ros/mocap_tracker.hpp"

namespace {

using namespace pf_tracker;
using Clock = std::chrono::steady_clock;

template <class M>
std::vector<std::uint8_t> serialize(const M& m) {
  std::vector<std::uint8_t> buf(ros::serialization::serializationLength(m));
  ros::serialization::OStream s(buf.data(), static_cast<std::uint32_t>(buf.size()));
  ros::serialization::serialize(s, m);
  return buf;
}

template <class M>
M deserialize(std::vector<std::uint8_t>& buf) {
  M m;
  ros::serialization::IStream s(buf.data(), static_cast<std::uint32_t>(buf.size()));
  ros::serialization::deserialize(s, m);
  return m;
}

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

volatile double g_sink = 0.0;  // keeps the optimiser from dropping the work

}  // namespace

int main() {
  constexpr int kSamples = 200000;
  constexpr double kRate = 120.0;
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 1e-3);
  std::vector<Eigen::Vector3d> p(kSamples);
  for (int i = 0; i < kSamples; ++i) {
    const double t = i / kRate;
    p[i] = Eigen::Vector3d(std::cos(t) + noise(rng), std::sin(t) + noise(rng), 1.0 + noise(rng));
  }
  const Eigen::Quaterniond q = Eigen::Quaterniond::Identity();

  // ---- 1. per-sample cost ----
  BodyFilter f;
  auto t0 = Clock::now();
  for (int i = 0; i < kSamples; ++i) f.update(i / kRate, p[i], q);
  const double filter_ns = std::chrono::duration<double, std::nano>(Clock::now() - t0).count() / kSamples;
  g_sink = f.estimate().velocity_W.x();
  Eigen::Vector3d prev = p[0], v = Eigen::Vector3d::Zero();
  double prev_t = 0.0;
  t0 = Clock::now();
  for (int i = 1; i < kSamples; ++i) {
    const double t = i / kRate;
    v = (p[i] - prev) / (t - prev_t);
    prev = p[i];
    prev_t = t;
    g_sink = g_sink + v.x();
  }
  const double fd_ns = std::chrono::duration<double, std::nano>(Clock::now() - t0).count() / (kSamples - 1);
  std::printf("filter update: %.0f ns/sample; finite difference: %.1f ns/sample; ratio %.1fx\n", filter_ns, fd_ns,
              filter_ns / fd_ns);
  std::printf("  at 120 Hz x 10 bodies the filter uses %.4f %% of one core\n", filter_ns * 1200 * 1e-9 * 100);

  // ---- 2. tf arrival -> odom serialised ----
  constexpr int kBodies = 5, kMessages = 20000;
  std::vector<BodyConfig> bodies;
  for (int b = 0; b < kBodies; ++b) {
    BodyConfig c;
    c.name = c.frame = "body" + std::to_string(b);
    c.role = BodyRole::kTarget;
    bodies.push_back(c);
  }
  MocapTracker tracker(bodies, BodyFilterConfig(), "world");
  std::vector<std::vector<std::uint8_t>> wire;
  for (int m = 0; m < kMessages; ++m) {
    tf2_msgs::TFMessage msg;
    for (int b = 0; b < kBodies; ++b) {
      geometry_msgs::TransformStamped t;
      t.header.stamp.fromSec(1000.0 + m / kRate);
      t.header.frame_id = "world";
      t.child_frame_id = bodies[b].frame;
      t.transform.translation.x = p[m].x() + b;
      t.transform.translation.y = p[m].y();
      t.transform.translation.z = p[m].z();
      t.transform.rotation.w = 1.0;
      msg.transforms.push_back(t);
    }
    wire.push_back(serialize(msg));
  }
  std::vector<double> path_us, relay_us;
  std::size_t bytes = 0;
  for (int m = 0; m < kMessages; ++m) {
    const double now_s = 1000.0 + m / kRate + 0.002;
    auto a = Clock::now();
    const auto msg = deserialize<tf2_msgs::TFMessage>(wire[m]);
    for (std::size_t i : tracker.addTransforms(msg, now_s, false)) bytes += serialize(tracker.odometry(i, now_s)).size();
    bytes += serialize(tracker.array(now_s)).size();
    path_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - a).count());

    a = Clock::now();
    const auto relay = deserialize<tf2_msgs::TFMessage>(wire[m]);
    for (const auto& t : relay.transforms) {
      nav_msgs::Odometry o;
      o.header = t.header;
      o.child_frame_id = t.child_frame_id;
      o.pose.pose.position.x = t.transform.translation.x;
      o.pose.pose.position.y = t.transform.translation.y;
      o.pose.pose.position.z = t.transform.translation.z;
      o.pose.pose.orientation = t.transform.rotation;
      bytes += serialize(o).size();
    }
    relay_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - a).count());
  }
  g_sink = g_sink + static_cast<double>(bytes);
  const std::size_t warm = 100;  // skip warm-up messages (filters not yet valid publish nothing)
  path_us.erase(path_us.begin(), path_us.begin() + warm);
  relay_us.erase(relay_us.begin(), relay_us.begin() + warm);
  const double pm = percentile(path_us, 0.5), rm = percentile(relay_us, 0.5);
  std::printf("tf arrival -> %d odoms + array serialised: median %.1f us, p99 %.1f us per TFMessage of %d bodies\n",
              kBodies, pm, percentile(path_us, 0.99), kBodies);
  std::printf("relay baseline (deserialise + serialise, no filter): median %.1f us, p99 %.1f us; ratio %.2fx\n", rm,
              percentile(relay_us, 0.99), pm / rm);
  std::printf("  added latency of the mocap nodelet per TFMessage: %.1f us (1 frame at 120 Hz = 8333 us)\n", pm - rm);
  return 0;
}
