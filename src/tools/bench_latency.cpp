// bench_latency: how long from a mocap sample's stamp to the AT*PCMD datagram that carries the command
// computed from that sample leaving the driver's socket, in the running full stack on the emulator.
//
// It starts `roslaunch pf_tracker full_stack.launch fleet:=config/fleet_bench.yaml` on a private master,
// sits as a UDP proxy between the driver (which talks to 127.0.0.28) and the emulator (127.0.0.29),
// timestamps every AT datagram as it arrives, and matches each AT*PCMD to the ControllerState whose
// cmd_vel it carries (the state's stamp is the stamp of the mocap sample the command came from).
// mocap_sim runs with zero simulated latency here, so the figure is our pipeline alone (mocap_sim tf ->
// MocapNodelet -> ObstacleMapNodelet -> ControllerNodelet -> ArdroneDriverNodelet -> socket).
// Baseline measured in the same run: the same stamp to the ControllerState reaching this process
// (the ROS part of the path); the ratio says what the driver and its socket add on top.
#include "pf_tracker/ControllerState.h"
#include "pf_tracker/SetMode.h"
#include "pf_tracker/core/ardrone/at_command.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <ros/package.h>
#include <ros/ros.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

namespace {

constexpr const char* kProxyIp = "127.0.0.28";     // the driver's drone_ip in fleet_bench.yaml
constexpr const char* kEmulatorIp = "127.0.0.29";  // where the emulator binds
constexpr double kMeasureSeconds = 20.0;

using Key = std::tuple<std::int32_t, std::int32_t, std::int32_t, std::int32_t>;

double wallNow() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

int udpSocket(const char* ip, int port) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) throw std::runtime_error("socket() failed");
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  ::inet_pton(AF_INET, ip, &a.sin_addr);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0) {
    throw std::runtime_error(std::string("cannot bind ") + ip + ":" + std::to_string(port));
  }
  return fd;
}

/// Forwards driver <-> emulator on one port; calls onAt for datagrams from the driver on the AT port.
class Proxy {
 public:
  Proxy() : at_fd_(udpSocket(kProxyIp, pf_tracker::ardrone::kAtPort)),
            nav_fd_(udpSocket(kProxyIp, pf_tracker::ardrone::kNavdataPort)) {
    emulator_.sin_family = AF_INET;
    ::inet_pton(AF_INET, kEmulatorIp, &emulator_.sin_addr);
    thread_ = std::thread([this] { run(); });
  }
  ~Proxy() {
    running_ = false;
    thread_.join();
    ::close(at_fd_);
    ::close(nav_fd_);
  }
  /// PCMD argument bit patterns -> first arrival time [s].
  std::map<Key, double> arrivals() {
    std::lock_guard<std::mutex> l(mutex_);
    return arrivals_;
  }

 private:
  void run() {
    pollfd fds[2] = {{at_fd_, POLLIN, 0}, {nav_fd_, POLLIN, 0}};
    char buf[4096];
    sockaddr_in driver_nav{};
    bool have_driver_nav = false;
    while (running_) {
      if (::poll(fds, 2, 100) <= 0) continue;
      for (int i = 0; i < 2; ++i) {
        if (!(fds[i].revents & POLLIN)) continue;
        sockaddr_in from{};
        socklen_t len = sizeof(from);
        const ssize_t n = ::recvfrom(fds[i].fd, buf, sizeof(buf), 0, reinterpret_cast<sockaddr*>(&from), &len);
        if (n <= 0) continue;
        const double t = wallNow();
        const bool from_emulator = from.sin_addr.s_addr == emulator_.sin_addr.s_addr;
        sockaddr_in to = emulator_;
        if (i == 0) {
          to.sin_port = htons(pf_tracker::ardrone::kAtPort);
          record(std::string(buf, static_cast<std::size_t>(n)), t);
        } else if (from_emulator) {
          if (!have_driver_nav) continue;
          to = driver_nav;
        } else {
          driver_nav = from;
          have_driver_nav = true;
          to.sin_port = htons(pf_tracker::ardrone::kNavdataPort);
        }
        ::sendto(fds[i].fd, buf, static_cast<std::size_t>(n), 0, reinterpret_cast<sockaddr*>(&to), sizeof(to));
      }
    }
  }
  void record(const std::string& datagram, double t) {
    std::istringstream lines(datagram);
    std::string line;
    while (std::getline(lines, line, '\r')) {
      const auto pos = line.find("AT*PCMD=");
      if (pos == std::string::npos) continue;
      std::vector<long long> v;
      std::istringstream args(line.substr(pos + 8));
      std::string a;
      while (std::getline(args, a, ',')) v.push_back(std::atoll(a.c_str()));
      if (v.size() < 6 || v[1] == 0) continue;  // flag 0: hover, carries no command
      const Key k{static_cast<std::int32_t>(v[2]), static_cast<std::int32_t>(v[3]),
                  static_cast<std::int32_t>(v[4]), static_cast<std::int32_t>(v[5])};
      std::lock_guard<std::mutex> l(mutex_);
      arrivals_.emplace(k, t);  // the first datagram carrying it; repeats are resends
    }
  }

  int at_fd_, nav_fd_;
  sockaddr_in emulator_{};
  std::atomic<bool> running_{true};
  std::mutex mutex_;
  std::map<Key, double> arrivals_;
  std::thread thread_;
};

struct Sample {
  double stamp_s, received_s;
};

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return -1.0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(p * (v.size() - 1) + 0.5))];
}

int freePort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  ::inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a));
  socklen_t len = sizeof(a);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  const int port = ntohs(a.sin_port);
  ::close(fd);
  return port;
}

bool callFleet(const std::string& mode) {
  pf_tracker::SetMode srv;
  srv.request.mode = mode;
  if (!ros::service::call("/fleet/set_mode", srv)) return false;
  if (!srv.response.success) std::fprintf(stderr, "bench_latency: %s: %s\n", mode.c_str(), srv.response.message.c_str());
  return srv.response.success;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string master = "http://127.0.0.1:" + std::to_string(freePort());
  ::setenv("ROS_MASTER_URI", master.c_str(), 1);
  const pid_t child = ::fork();
  if (child == 0) {
    ::setpgid(0, 0);
    const std::string log = "/tmp/bench_latency_roslaunch.log";
    std::freopen(log.c_str(), "w", stdout);
    std::freopen(log.c_str(), "a", stderr);
    ::execlp("roslaunch", "roslaunch", "pf_tracker", "full_stack.launch", "fleet:=$(find pf_tracker)/config/fleet_bench.yaml",
             "rviz:=false", "headless:=true", "mocap_latency:=0.0", static_cast<char*>(nullptr));
    std::_Exit(127);
  }
  int rc = 1;
  {
    std::unique_ptr<Proxy> proxy;
    try {
      proxy = std::make_unique<Proxy>();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench_latency: %s\n", e.what());
      ::kill(-child, SIGINT);
      ::waitpid(child, nullptr, 0);
      return 1;
    }
    ros::init(argc, argv, "bench_latency", ros::init_options::NoSigintHandler);
    for (int i = 0; i < 300 && !ros::master::check(); ++i) ros::WallDuration(0.1).sleep();
    ros::NodeHandle nh;
    std::mutex m;
    std::map<Key, Sample> computed;
    std::vector<double> ros_latency;
    bool recording = false;
    ros::Subscriber sub = nh.subscribe<pf_tracker::ControllerState>(
        "/drone1/controller/state", 100, [&](const pf_tracker::ControllerState::ConstPtr& s) {
          const double now = wallNow();
          std::lock_guard<std::mutex> l(m);
          if (!recording || s->mode != pf_tracker::ControllerState::TRACK || !s->hold_reason.empty()) return;
          // the driver's PCMD arguments for this cmd_vel: clamp(-y), clamp(-x), clamp(z), clamp(-yaw) as float32
          const auto at = [](double x) {
            return pf_tracker::ardrone::floatToAtInt(static_cast<float>(std::clamp(x, -1.0, 1.0)));
          };
          const Key k{at(-s->cmd_vel.linear.y), at(-s->cmd_vel.linear.x), at(s->cmd_vel.linear.z),
                      at(-s->cmd_vel.angular.z)};
          computed.emplace(k, Sample{s->header.stamp.toSec(), now});
          ros_latency.push_back(now - s->header.stamp.toSec());
        });
    ros::AsyncSpinner spinner(2);
    spinner.start();
    bool ok = ros::service::waitForService("/fleet/set_mode", ros::Duration(60.0));
    for (int i = 0; ok && i < 40 && !callFleet("TAKEOFF"); ++i) ros::WallDuration(0.5).sleep();
    ros::WallDuration(6.0).sleep();  // takeoff and settle
    bool tracking = false;
    for (int i = 0; ok && i < 20 && !(tracking = callFleet("TRACK")); ++i) ros::WallDuration(0.5).sleep();
    if (tracking) {
      { std::lock_guard<std::mutex> l(m); recording = true; }
      ros::WallDuration(kMeasureSeconds).sleep();
      { std::lock_guard<std::mutex> l(m); recording = false; }
      callFleet("LAND");
      const std::map<Key, double> at = proxy->arrivals();
      std::vector<double> end_to_end;
      std::lock_guard<std::mutex> l(m);
      for (const auto& [k, s] : computed) {
        const auto it = at.find(k);
        if (it != at.end() && it->second >= s.stamp_s) end_to_end.push_back(it->second - s.stamp_s);
      }
      const double p50 = percentile(end_to_end, 0.5), p99 = percentile(end_to_end, 0.99);
      const double b50 = percentile(ros_latency, 0.5), b99 = percentile(ros_latency, 0.99);
      std::printf("mocap stamp -> AT*PCMD leaving the driver socket: p50 %.2f ms  p99 %.2f ms  (%zu of %zu commands matched)\n",
                  p50 * 1e3, p99 * 1e3, end_to_end.size(), computed.size());
      std::printf("baseline, mocap stamp -> ControllerState received by a ROS node: p50 %.2f ms  p99 %.2f ms\n",
                  b50 * 1e3, b99 * 1e3);
      if (b50 > 0) std::printf("ratio AT/baseline: p50 %.2f  p99 %.2f\n", p50 / b50, p99 / b99);
      rc = end_to_end.empty() ? 1 : 0;
    } else {
      std::fprintf(stderr, "bench_latency: the stack did not reach TRACK (see /tmp/bench_latency_roslaunch.log)\n");
    }
    spinner.stop();
    ros::shutdown();
  }
  ::kill(-child, SIGINT);
  for (int i = 0; i < 150; ++i) {
    if (::waitpid(child, nullptr, WNOHANG) == child) return rc;
    ::usleep(100000);
  }
  ::kill(-child, SIGKILL);
  ::waitpid(child, nullptr, 0);
  return rc;
}
