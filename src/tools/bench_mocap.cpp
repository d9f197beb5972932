// bench_mocap: cost of the motion-capture path, against baselines measured in the same run.
//  1. BodyFilter::update per sample vs a plain finite-difference velocity estimator (same samples).
//  2. tf arrival -> odom ready: deserialise a TFMessage of 5 bodies (what roscpp does on arrival), run
//     MocapNodelet's MocapTracker, build and serialise each Odometry and the BodyArray (what publish()
//     does for a remote subscriber). Baseline: a relay that deserialises the same TFMessage and
//     serialises one Odometry per transform without filtering.
//  3. End to end over ROS: starts a private rosmaster (free port), MocapNodelet standalone and, as
//     baseline, this program in --relay mode (subscribes /tf, republishes each sample as Odometry
//     unfiltered); publishes 5 bodies at 120 Hz on /tf and measures tf publication -> odom receipt
//     for both. Skipped with a message if rosmaster or the nodelet cannot be started.
// Prints per-sample / per-message times and ratios.
#include <ros/ros.h>
#include <ros/serialization.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fcntl.h>
#include <fstream>
#include <mutex>
#include <random>
#include <string>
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

constexpr int kBodies = 5;
constexpr double kRate = 120.0;

pid_t spawn(const std::vector<std::string>& args) {
  const pid_t pid = fork();
  if (pid == 0) {
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    setpgid(0, 0);  // own process group: stopped as a group, by its id
    const int devnull = open("/dev/null", O_WRONLY);
    dup2(devnull, 1);
    dup2(devnull, 2);
    execvp(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

void stop(pid_t pid) {
  if (pid <= 0) return;
  kill(-pid, SIGINT);
  for (int i = 0; i < 100; ++i) {
    if (waitpid(pid, nullptr, WNOHANG) == pid) return;
    usleep(50000);
  }
  kill(-pid, SIGKILL);
  waitpid(pid, nullptr, 0);
}

// --relay: the baseline of the end-to-end measurement, same transport without the filter.
int relay(int argc, char** argv) {
  ros::init(argc, argv, "bench_mocap_relay");
  ros::NodeHandle nh;
  ros::Publisher pub = nh.advertise<nav_msgs::Odometry>("relay/odom", 50);
  ros::Subscriber sub = nh.subscribe<tf2_msgs::TFMessage>(
      "/tf", 100,
      boost::function<void(const tf2_msgs::TFMessage::ConstPtr&)>([&pub](const tf2_msgs::TFMessage::ConstPtr& m) {
        for (const auto& t : m->transforms) {
          if (t.child_frame_id != "body0") continue;
          nav_msgs::Odometry o;
          o.header = t.header;
          o.pose.pose.position.x = t.transform.translation.x;
          o.pose.pose.orientation = t.transform.rotation;
          pub.publish(o);
        }
      }),
      ros::VoidConstPtr(), ros::TransportHints().tcpNoDelay());
  ros::spin();
  return 0;
}

void endToEnd(const char* self) {
  const int port = 20000 + static_cast<int>(getpid() % 20000);
  const std::string uri = "http://127.0.0.1:" + std::to_string(port);
  setenv("ROS_MASTER_URI", uri.c_str(), 1);
  const std::string bodies = "/tmp/bench_mocap_" + std::to_string(getpid()) + ".yaml";
  {
    std::ofstream f(bodies);
    f << "bodies:\n";
    for (int b = 0; b < kBodies; ++b) f << "  - {name: body" << b << ", role: target}\n";
  }
  const pid_t master = spawn({"rosmaster", "--core", "-p", std::to_string(port)});
  int argc = 1;
  char name[] = "bench_mocap";
  char* argv[] = {name, nullptr};
  ros::init(argc, argv, "bench_mocap", ros::init_options::NoSigintHandler);
  bool up = false;
  for (int i = 0; i < 100 && !up; ++i) {
    up = ros::master::check();
    if (!up) usleep(100000);
  }
  pid_t nodelet = -1, relay_pid = -1;
  auto finish = [&](const char* why) {
    if (why) std::printf("end to end: skipped (%s)\n", why);
    stop(nodelet);
    stop(relay_pid);
    stop(master);
    std::remove(bodies.c_str());
  };
  if (!up) return finish("could not start rosmaster");
  nodelet = spawn({"rosrun", "nodelet", "nodelet", "standalone", "pf_tracker/MocapNodelet", "__name:=mocap",
                   "_bodies_file:=" + bodies});
  relay_pid = spawn({self, "--relay"});
  {
    ros::NodeHandle nh;
    std::mutex mu;
    std::vector<double> mocap_ms, relay_ms;
    auto record = [&mu](std::vector<double>* out) {
      return boost::function<void(const nav_msgs::Odometry::ConstPtr&)>([&mu, out](const nav_msgs::Odometry::ConstPtr& m) {
        std::lock_guard<std::mutex> lock(mu);
        out->push_back((ros::Time::now() - m->header.stamp).toSec() * 1e3);
      });
    };
    const ros::TransportHints hints = ros::TransportHints().tcpNoDelay();
    ros::Subscriber a = nh.subscribe<nav_msgs::Odometry>("body0/odom", 100, record(&mocap_ms), ros::VoidConstPtr(), hints);
    ros::Subscriber b = nh.subscribe<nav_msgs::Odometry>("relay/odom", 100, record(&relay_ms), ros::VoidConstPtr(), hints);
    ros::Publisher tf = nh.advertise<tf2_msgs::TFMessage>("/tf", 100);
    ros::AsyncSpinner spinner(1);
    spinner.start();
    bool ready = false;
    for (int i = 0; i < 300 && !ready; ++i) {  // up to 30 s: rosrun + plugin loading on a busy machine
      ready = tf.getNumSubscribers() >= 2 && a.getNumPublishers() >= 1 && b.getNumPublishers() >= 1;
      if (!ready) usleep(100000);
    }
    if (!ready) return finish("MocapNodelet or relay did not come up; is the workspace sourced?");
    constexpr int kFrames = 720, kWarm = 60;
    ros::WallRate rate(kRate);
    for (int k = 0; k < kFrames; ++k) {
      tf2_msgs::TFMessage msg;
      const ros::Time now = ros::Time::now();
      for (int i = 0; i < kBodies; ++i) {
        geometry_msgs::TransformStamped t;
        t.header.stamp = now;
        t.header.frame_id = "world";
        t.child_frame_id = "body" + std::to_string(i);
        t.transform.translation.x = 0.5 * k / kRate + i;
        t.transform.rotation.w = 1.0;
        msg.transforms.push_back(t);
      }
      tf.publish(msg);
      rate.sleep();
    }
    usleep(200000);
    spinner.stop();
    std::lock_guard<std::mutex> lock(mu);
    if (mocap_ms.size() < kFrames / 2 || relay_ms.size() < kFrames / 2) return finish("too few odoms received");
    mocap_ms.erase(mocap_ms.begin(), mocap_ms.begin() + kWarm);
    relay_ms.erase(relay_ms.begin(), relay_ms.begin() + kWarm);
    const double m50 = percentile(mocap_ms, 0.5), r50 = percentile(relay_ms, 0.5);
    std::printf("end to end over ROS TCP (tf published -> odom received), %zu samples:\n", mocap_ms.size());
    std::printf("  MocapNodelet: median %.3f ms, p99 %.3f ms\n", m50, percentile(mocap_ms, 0.99));
    std::printf("  relay baseline (no filter): median %.3f ms, p99 %.3f ms; ratio %.2fx, difference %.3f ms\n", r50,
                percentile(relay_ms, 0.99), m50 / r50, m50 - r50);
  }
  finish(nullptr);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc > 1 && std::string(argv[1]) == "--relay") return relay(argc, argv);
  constexpr int kSamples = 200000;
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
  constexpr int kMessages = 20000;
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
  std::fflush(stdout);
  endToEnd(argv[0]);
  return 0;
}
