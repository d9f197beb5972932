// bench_latency: how long from a mocap sample's stamp to the AT*PCMD datagram that carries the command
// computed from that sample leaving the driver's socket, in the running full stack on the emulator,
// with 1 drone and with N drones (issue 14's scale check on the full stack).
//
//     bench_latency [--drones 1,10] [--seconds 20]
//
// For each fleet size it writes a fleet YAML (/tmp/bench_latency_fleet<N>.yaml: N drones in a 5-column
// grid of cells 3.4 x 3.8 m, each following its own target on a 0.3 m circle at 0.3 m/s, the open map,
// mocap_sim at 120 Hz), starts `roslaunch pf_tracker full_stack.launch` on a private master, sits as a
// UDP proxy between each driver (which talks to 127.0.0.(100+i)) and the emulator (127.0.0.(150+i)),
// timestamps every AT datagram as it arrives, and matches each AT*PCMD to the ControllerState whose
// cmd_vel it carries (the state's stamp is the stamp of the mocap sample the command came from).
// mocap_sim runs with zero simulated latency here, so the figure is our pipeline alone (mocap_sim tf ->
// MocapNodelet -> ObstacleMapNodelet -> ControllerNodelet -> ArdroneDriverNodelet -> socket).
// Baseline measured in the same run: the same stamp to the ControllerState reaching this process
// (the ROS part of the path); the ratio says what the driver and its socket add on top. The N-drone run
// is compared with the 1-drone run of the same invocation.
// Ground truth (/sim/<drone>/truth) gives the smallest centre distance between any two drones and each
// drone's standoff error; CPU seconds per process of the launch (from /proc) say where the time goes.
#include "pf_tracker/ControllerState.h"
#include "pf_tracker/SetMode.h"
#include "pf_tracker/core/ardrone/at_command.hpp"

#include <arpa/inet.h>
#include <dirent.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nav_msgs/Odometry.h>
#include <ros/ros.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

namespace {

constexpr double kStandoffM = 1.0;  // the controller's default standoff radius
constexpr double kHullContactM = 0.6;  // two 0.3 m hulls touch below this centre distance

using Key = std::tuple<std::int32_t, std::int32_t, std::int32_t, std::int32_t>;

double wallNow() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::string proxyIp(int i) { return "127.0.0." + std::to_string(100 + i); }     // the driver's drone_ip
std::string emulatorIp(int i) { return "127.0.0." + std::to_string(150 + i); }  // where the emulator binds

int udpSocket(const std::string& ip, int port) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) throw std::runtime_error("socket() failed");
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  ::inet_pton(AF_INET, ip.c_str(), &a.sin_addr);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0) {
    ::close(fd);
    throw std::runtime_error("cannot bind " + ip + ":" + std::to_string(port));
  }
  return fd;
}

/// Forwards driver <-> emulator of one drone; records the arrival of every AT*PCMD from the driver.
class Proxy {
 public:
  Proxy(const std::string& proxy_ip, const std::string& emulator_ip)
      : at_fd_(udpSocket(proxy_ip, pf_tracker::ardrone::kAtPort)),
        nav_fd_(udpSocket(proxy_ip, pf_tracker::ardrone::kNavdataPort)) {
    emulator_.sin_family = AF_INET;
    ::inet_pton(AF_INET, emulator_ip.c_str(), &emulator_.sin_addr);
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

/// Cell i of the grid: 5 columns 3.4 m apart, rows 3.8 m apart (a drone 1 m from its target on a 0.3 m
/// circle stays >= 0.8 m from any neighbour's reach).
void cell(int i, double& x, double& y) {
  const int col = i % 5, row = i / 5;
  x = (col - 2) * 3.4;
  y = (row % 2 == 0 ? -1.9 : 1.9) + (row / 2) * 7.6;
}

std::string writeFleet(int n) {
  const std::string path = "/tmp/bench_latency_fleet" + std::to_string(n) + ".yaml";
  std::ofstream f(path);
  const double y_max = 1.9 + ((n - 1) / 10) * 7.6 + 1.6;
  f << "# generated by bench_latency: " << n << " drone(s), each following its own target\n"
    << "controller:\n  geofence: {min: [-8.5, -3.5, 0.0], max: [8.5, " << y_max << ", 2.8]}\n"
    << "  mocap_rate_hz: 120.0\n"
    << "drones:\n";
  for (int i = 0; i < n; ++i) {
    double x, y;
    cell(i, x, y);
    f << "  - {name: drone" << i + 1 << ", ip: " << emulatorIp(i) << ", driver_ip: " << proxyIp(i) << ", x: " << x - 1.0
      << ", y: " << y << ", z: 0.0, yaw: 0.0, target: t" << i + 1 << ", mapping: model}\n";
  }
  f << "bodies:\n";
  for (int i = 0; i < n; ++i) f << "  - {name: drone" << i + 1 << ", role: drone}\n";
  for (int i = 0; i < n; ++i) {
    double x, y;
    cell(i, x, y);
    f << "  - {name: t" << i + 1 << ", role: target, trajectory: {type: circle, center: [" << x << ", " << y
      << ", 1.0], radius: 0.3, speed: 0.3, phase: " << 0.6 * i << "}}\n";
  }
  return path;
}

/// CPU seconds (user + system) of every process below root, by command name.
std::map<std::string, double> cpuByProcess(pid_t root) {
  std::map<int, std::vector<int>> children;
  std::map<int, std::pair<std::string, double>> info;
  const double tick = static_cast<double>(::sysconf(_SC_CLK_TCK));
  DIR* d = ::opendir("/proc");
  if (!d) return {};
  while (dirent* e = ::readdir(d)) {
    const int pid = std::atoi(e->d_name);
    if (pid <= 0) continue;
    std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
    std::string stat((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    const auto open = stat.find('('), close = stat.rfind(')');
    if (open == std::string::npos || close == std::string::npos) continue;
    std::istringstream rest(stat.substr(close + 2));
    std::string field;
    std::vector<std::string> v;
    while (rest >> field) v.push_back(field);
    if (v.size() < 13) continue;
    children[std::atoi(v[1].c_str())].push_back(pid);  // v[1]: ppid
    info[pid] = {stat.substr(open + 1, close - open - 1), (std::atof(v[11].c_str()) + std::atof(v[12].c_str())) / tick};
  }
  ::closedir(d);
  // name a process by its ROS node (__name:=) when it has one: "nodelet" alone says nothing
  std::map<std::string, double> out;
  std::vector<int> todo{root};
  while (!todo.empty()) {
    const int pid = todo.back();
    todo.pop_back();
    for (int c : children[pid]) todo.push_back(c);
    if (!info.count(pid)) continue;
    std::ifstream cmd("/proc/" + std::to_string(pid) + "/cmdline");
    std::string arg, name = info[pid].first;
    while (std::getline(cmd, arg, '\0')) {
      if (arg.rfind("__name:=", 0) == 0) name = arg.substr(8);
    }
    out[name] += info[pid].second;
  }
  return out;
}

struct RunResult {
  bool ok = false;
  int drones = 0;
  double p50 = -1, p99 = -1, b50 = -1, b99 = -1;
  std::size_t matched = 0, computed = 0;
  double min_separation_m = 1e9, worst_tracking_rms_m = 0.0, states_per_drone_hz = 0.0;
  std::map<std::string, double> cpu_s;  // during the recording window
  double seconds = 0.0;
};

struct DroneRecord {
  std::map<Key, Sample> computed;
  std::vector<double> ros_latency;
  std::size_t states = 0;
  double x = NAN, y = NAN, z = NAN, tx = NAN, ty = NAN;
  double err_sq = 0.0;
  std::size_t err_n = 0;
};

RunResult runFleet(int argc, char** argv, int n, double seconds) {
  RunResult r;
  r.drones = n;
  r.seconds = seconds;
  const std::string fleet = writeFleet(n);
  const std::string master = "http://127.0.0.1:" + std::to_string(freePort());
  ::setenv("ROS_MASTER_URI", master.c_str(), 1);
  const pid_t child = ::fork();
  if (child == 0) {
    ::setpgid(0, 0);
    const std::string log = "/tmp/bench_latency_roslaunch" + std::to_string(n) + ".log";
    std::freopen(log.c_str(), "w", stdout);
    std::freopen(log.c_str(), "a", stderr);
    const std::string fleet_arg = "fleet:=" + fleet;
    ::execlp("roslaunch", "roslaunch", "pf_tracker", "full_stack.launch", fleet_arg.c_str(),
             "map:=$(find pf_tracker)/config/scenarios/map_open.yaml", "rviz:=false", "headless:=true",
             "mocap_latency:=0.0", static_cast<char*>(nullptr));
    std::_Exit(127);
  }
  {
    std::vector<std::unique_ptr<Proxy>> proxies;
    try {
      for (int i = 0; i < n; ++i) proxies.push_back(std::make_unique<Proxy>(proxyIp(i), emulatorIp(i)));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "bench_latency: %s\n", e.what());
      proxies.clear();
      ::kill(-child, SIGINT);
      ::waitpid(child, nullptr, 0);
      return r;
    }
    if (!ros::isInitialized()) ros::init(argc, argv, "bench_latency", ros::init_options::NoSigintHandler);
    ros::master::setRetryTimeout(ros::WallDuration(1.0));
    for (int i = 0; i < 300 && !ros::master::check(); ++i) ros::WallDuration(0.1).sleep();
    ros::start();
    std::vector<DroneRecord> rec(static_cast<std::size_t>(n));
    std::mutex m;
    bool recording = false;
    std::vector<ros::Subscriber> subs;
    {
      ros::NodeHandle nh;
      for (int i = 0; i < n; ++i) {
        const std::string name = "drone" + std::to_string(i + 1), target = "t" + std::to_string(i + 1);
        DroneRecord* d = &rec[static_cast<std::size_t>(i)];
        subs.push_back(nh.subscribe<pf_tracker::ControllerState>(
            "/" + name + "/controller/state", 100, [&, d](const pf_tracker::ControllerState::ConstPtr& s) {
              const double now = wallNow();
              std::lock_guard<std::mutex> l(m);
              if (!recording || s->mode != pf_tracker::ControllerState::TRACK) return;
              ++d->states;
              if (!s->hold_reason.empty()) return;
              // the driver's PCMD arguments for this cmd_vel: clamp(-y), clamp(-x), clamp(z), clamp(-yaw) as float32
              const auto at = [](double x) {
                return pf_tracker::ardrone::floatToAtInt(static_cast<float>(std::clamp(x, -1.0, 1.0)));
              };
              const Key k{at(-s->cmd_vel.linear.y), at(-s->cmd_vel.linear.x), at(s->cmd_vel.linear.z),
                          at(-s->cmd_vel.angular.z)};
              d->computed.emplace(k, Sample{s->header.stamp.toSec(), now});
              d->ros_latency.push_back(now - s->header.stamp.toSec());
            }));
        subs.push_back(nh.subscribe<nav_msgs::Odometry>(
            "/sim/" + name + "/truth", 50, [&, d, i, n](const nav_msgs::Odometry::ConstPtr& o) {
              std::lock_guard<std::mutex> l(m);
              d->x = o->pose.pose.position.x;
              d->y = o->pose.pose.position.y;
              d->z = o->pose.pose.position.z;
              if (!recording) return;
              for (int j = 0; j < n; ++j) {  // every pair, judged at each truth sample of either drone
                const DroneRecord& e = rec[static_cast<std::size_t>(j)];
                if (j == i || std::isnan(e.x)) continue;
                r.min_separation_m = std::min(r.min_separation_m, std::hypot(d->x - e.x, d->y - e.y, d->z - e.z));
              }
              if (!std::isnan(d->tx)) {
                const double err = std::hypot(d->x - d->tx, d->y - d->ty) - kStandoffM;
                d->err_sq += err * err;
                ++d->err_n;
              }
            }));
        subs.push_back(nh.subscribe<nav_msgs::Odometry>(
            "/sim/" + target + "/truth", 50, [&, d](const nav_msgs::Odometry::ConstPtr& o) {
              std::lock_guard<std::mutex> l(m);
              d->tx = o->pose.pose.position.x;
              d->ty = o->pose.pose.position.y;
            }));
      }
    }
    ros::AsyncSpinner spinner(2);
    spinner.start();
    bool ok = ros::service::waitForService("/fleet/set_mode", ros::Duration(90.0));
    bool airborne = false;
    for (int i = 0; ok && i < 60 && !(airborne = callFleet("TAKEOFF")); ++i) ros::WallDuration(0.5).sleep();
    ros::WallDuration(8.0).sleep();  // takeoff and settle
    bool tracking = false;
    for (int i = 0; airborne && i < 30 && !(tracking = callFleet("TRACK")); ++i) ros::WallDuration(0.5).sleep();
    if (tracking) {
      ros::WallDuration(4.0).sleep();  // the approach to the standoff ring is not tracking
      const std::map<std::string, double> cpu0 = cpuByProcess(child);
      { std::lock_guard<std::mutex> l(m); recording = true; }
      ros::WallDuration(seconds).sleep();
      { std::lock_guard<std::mutex> l(m); recording = false; }
      const std::map<std::string, double> cpu1 = cpuByProcess(child);
      for (const auto& [name, s] : cpu1) r.cpu_s[name] = s - (cpu0.count(name) ? cpu0.at(name) : 0.0);
      callFleet("LAND");
      std::vector<double> end_to_end, ros_latency;
      std::lock_guard<std::mutex> l(m);
      for (int i = 0; i < n; ++i) {
        const DroneRecord& d = rec[static_cast<std::size_t>(i)];
        const std::map<Key, double> at = proxies[static_cast<std::size_t>(i)]->arrivals();
        for (const auto& [k, s] : d.computed) {
          const auto it = at.find(k);
          if (it != at.end() && it->second >= s.stamp_s) end_to_end.push_back(it->second - s.stamp_s);
        }
        ros_latency.insert(ros_latency.end(), d.ros_latency.begin(), d.ros_latency.end());
        r.computed += d.computed.size();
        r.states_per_drone_hz += static_cast<double>(d.states) / seconds / n;
        if (d.err_n > 0) r.worst_tracking_rms_m = std::max(r.worst_tracking_rms_m, std::sqrt(d.err_sq / d.err_n));
      }
      r.matched = end_to_end.size();
      r.p50 = percentile(end_to_end, 0.5);
      r.p99 = percentile(end_to_end, 0.99);
      r.b50 = percentile(ros_latency, 0.5);
      r.b99 = percentile(ros_latency, 0.99);
      r.ok = !end_to_end.empty();
    } else {
      std::fprintf(stderr, "bench_latency: %d drone(s): the stack did not reach TRACK (see /tmp/bench_latency_roslaunch%d.log)\n",
                   n, n);
    }
    spinner.stop();
    subs.clear();
    ros::shutdown();
    ros::waitForShutdown();
  }
  ::kill(-child, SIGINT);
  for (int i = 0; i < 200; ++i) {
    if (::waitpid(child, nullptr, WNOHANG) == child) return r;
    ::usleep(100000);
  }
  ::kill(-child, SIGKILL);
  ::waitpid(child, nullptr, 0);
  return r;
}

void print(const RunResult& r) {
  std::printf("%d drone(s): mocap stamp -> AT*PCMD leaving the driver socket: p50 %.2f ms  p99 %.2f ms  (%zu of %zu commands matched)\n",
              r.drones, r.p50 * 1e3, r.p99 * 1e3, r.matched, r.computed);
  std::printf("  baseline, mocap stamp -> ControllerState received by a ROS node: p50 %.2f ms  p99 %.2f ms\n",
              r.b50 * 1e3, r.b99 * 1e3);
  if (r.b50 > 0) std::printf("  ratio AT/baseline: p50 %.2f  p99 %.2f\n", r.p50 / r.b50, r.p99 / r.b99);
  std::printf("  controller states in TRACK per drone: %.1f Hz (mocap 120 Hz)\n", r.states_per_drone_hz);
  if (r.drones > 1) {
    std::printf("  ground truth: min centre distance between drones %.2f m (hull contact below %.2f m: %s)\n",
                r.min_separation_m, kHullContactM, r.min_separation_m >= kHullContactM ? "none" : "VIOLATION");
  }
  std::printf("  ground truth: worst standoff error RMS %.3f m\n", r.worst_tracking_rms_m);
  std::vector<std::pair<double, std::string>> cpu;
  double total = 0.0;
  for (const auto& [name, s] : r.cpu_s) {
    cpu.emplace_back(s, name);
    total += s;
  }
  std::sort(cpu.rbegin(), cpu.rend());
  std::ifstream loadavg("/proc/loadavg");  // other work on the machine moves the tail: say how much there was
  double load1 = -1.0;
  loadavg >> load1;
  std::printf("  machine load average (1 min) at the end: %.1f on %ld cores\n", load1, ::sysconf(_SC_NPROCESSORS_ONLN));
  std::printf("  CPU over the %.0f s window: %.0f %% of one core in all; top:", r.seconds, 100.0 * total / r.seconds);
  for (std::size_t i = 0; i < std::min<std::size_t>(5, cpu.size()); ++i) {
    std::printf(" %s %.0f %%%s", cpu[i].second.c_str(), 100.0 * cpu[i].first / r.seconds, i + 1 < std::min<std::size_t>(5, cpu.size()) ? "," : "\n");
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes{1, 10};
  double seconds = 20.0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--drones" && i + 1 < argc) {
      sizes.clear();
      std::istringstream list(argv[++i]);
      std::string n;
      while (std::getline(list, n, ',')) sizes.push_back(std::atoi(n.c_str()));
    } else if (a == "--seconds" && i + 1 < argc) {
      seconds = std::atof(argv[++i]);
    }
  }
  for (int n : sizes) {
    if (n < 1 || n > 50) {
      std::fprintf(stderr, "bench_latency: --drones takes fleet sizes 1..50, got %d\n", n);
      return 2;
    }
  }
  if (seconds <= 0.0) {
    std::fprintf(stderr, "bench_latency: --seconds must be positive\n");
    return 2;
  }
  // each fleet size in a process of its own: roscpp reads its master once per process
  int rc = 0;
  std::vector<std::pair<int, std::pair<double, double>>> figures;  // drones -> (p50, p99)
  for (int n : sizes) {
    const std::string result_file = "/tmp/bench_latency_result" + std::to_string(n) + ".txt";
    std::remove(result_file.c_str());
    std::fflush(stdout);
    const pid_t run = ::fork();
    if (run == 0) {
      const RunResult r = runFleet(argc, argv, n, seconds);
      if (r.ok) {
        print(r);
        std::ofstream(result_file) << r.p50 << " " << r.p99 << "\n";
      }
      std::fflush(stdout);
      std::_Exit(r.ok ? 0 : 1);
    }
    int status = 0;
    ::waitpid(run, &status, 0);
    double p50 = -1, p99 = -1;
    std::ifstream in(result_file);
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0 && (in >> p50 >> p99)) {
      figures.push_back({n, {p50, p99}});
    } else {
      rc = 1;
    }
  }
  if (figures.size() > 1 && figures.front().first == sizes.front()) {
    for (std::size_t i = 1; i < figures.size(); ++i) {
      std::printf("%d drones against %d: latency p50 %.2fx  p99 %.2fx\n", figures[i].first, figures.front().first,
                  figures[i].second.first / figures.front().second.first,
                  figures[i].second.second / figures.front().second.second);
    }
  }
  return rc;
}
