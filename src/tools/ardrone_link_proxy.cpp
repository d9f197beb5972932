// ardrone_link_proxy: sits between an AR.Drone client (our driver, ardrone_autonomy, node-ar-drone...)
// and a drone (real or the emulator) and injects seeded, scheduled link faults (core LinkFaultProxy).
// No ROS; roslaunch can start it as a node (it ignores roslaunch's __name:=/__log:= arguments).
//
//   ardrone_link_proxy --listen 127.0.0.30 --drone 127.0.0.31 [--faults faults.yaml]
//                      [--navdata-port 5554] [--at-port 5556] [--control-port 5559 | --no-control-relay]
//                      [--duration S] [--report-every S]
//                      [--start-file PATH]
//
// The client uses --listen as its drone address. Faults YAML (see readLinkFaultsYaml):
//   all: {loss_rate: 0.1, jitter_s: 0.02, seed: 7, phases: [{start_s: 10, end_s: 11.5, blackout: true}]}
// Against a real drone: --listen 127.0.0.30 --drone 192.168.1.1, and the driver's drone_ip:=127.0.0.30.
// PF_LOOPBACK_NET moves 127.0.0.N addresses like the emulator does (scripts/rostest_isolated.py).
// The TCP configuration port (--control-port, 5559) is relayed without faults, so a driver behind the
// proxy can read its configuration back.
// Prints the per-channel counters every --report-every seconds (default 0: only at exit).
// --start-file: datagrams pass untouched until PATH exists (a test creates it to strike at the moment it
// chooses); the schedules' clock starts then. A PATH left from an earlier run is removed at start.
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>

#include "pf_tracker/core/faults/link_fault_proxy.hpp"

namespace {

volatile std::sig_atomic_t g_stop = 0;  // set by the signal handler only
void onSignal(int) { g_stop = 1; }

std::string inLoopbackNet(const std::string& ip) {
  const char* net = std::getenv("PF_LOOPBACK_NET");
  const std::string prefix = "127.0.0.";
  if (net == nullptr || *net == '\0' || ip.compare(0, prefix.size(), prefix) != 0) return ip;
  return std::string(net) + "." + ip.substr(prefix.size());
}

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read faults file '" + path + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::uint16_t port(const std::string& text, const char* flag) {
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (end == text.c_str() || *end != '\0' || v <= 0 || v > 65535) {
    throw std::invalid_argument(std::string(flag) + " must be a port number, got '" + text + "'");
  }
  return static_cast<std::uint16_t>(v);
}

double seconds(const std::string& text, const char* flag) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != '\0' || !(v >= 0)) {
    throw std::invalid_argument(std::string(flag) + " must be a non-negative number of seconds, got '" + text + "'");
  }
  return v;
}

void print(const pf_tracker::faults::LinkFaultProxyCounters& c, double t) {
  auto line = [](const char* name, const pf_tracker::faults::LinkFaultCounters& k) {
    std::printf("  %-8s received %llu delivered %llu dropped %llu blacked_out %llu duplicated %llu reordered %llu corrupted %llu\n",
                name, (unsigned long long)k.received, (unsigned long long)k.delivered, (unsigned long long)k.dropped,
                (unsigned long long)k.blacked_out, (unsigned long long)k.duplicated, (unsigned long long)k.reordered,
                (unsigned long long)k.corrupted);
  };
  std::printf("ardrone_link_proxy: t = %.1f s\n", t);
  line("at", c.at);
  line("navdata", c.navdata);
  line("uplink", c.uplink);
  std::printf("  %-8s connections %llu upstream_failures %llu bytes_to_drone %llu bytes_to_client %llu (TCP, no faults)\n",
              "control", (unsigned long long)c.control.connections, (unsigned long long)c.control.upstream_failures,
              (unsigned long long)c.control.bytes_to_upstream, (unsigned long long)c.control.bytes_to_client);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    pf_tracker::faults::LinkFaultProxyConfig config;
    std::string faults_file, start_file;
    double duration_s = 0, report_every_s = 0;
    bool have_listen = false, have_drone = false;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (a.rfind("__", 0) == 0) continue;  // roslaunch's __name:=, __log:=
      if (a == "--no-control-relay") {
        config.relay_control = false;
        continue;
      }
      if (i + 1 >= argc) throw std::invalid_argument("option " + a + " needs a value");
      const std::string v = argv[++i];
      if (a == "--listen") config.listen_ip = inLoopbackNet(v), have_listen = true;
      else if (a == "--drone") config.drone_ip = inLoopbackNet(v), have_drone = true;
      else if (a == "--faults") faults_file = v;
      else if (a == "--start-file") start_file = v, config.wait_for_start = true;
      else if (a == "--navdata-port") config.navdata_port = port(v, "--navdata-port");
      else if (a == "--at-port") config.at_port = port(v, "--at-port");
      else if (a == "--control-port") config.control_port = port(v, "--control-port");
      else if (a == "--duration") duration_s = seconds(v, "--duration");
      else if (a == "--report-every") report_every_s = seconds(v, "--report-every");
      else throw std::invalid_argument("unknown option '" + a + "'");
    }
    if (!have_listen || !have_drone) throw std::invalid_argument("--listen and --drone are required");
    if (!faults_file.empty()) pf_tracker::faults::readLinkFaultsYaml(readFile(faults_file), faults_file, config);

    if (!start_file.empty()) std::remove(start_file.c_str());
    pf_tracker::faults::LinkFaultProxy proxy(config);
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
    proxy.start();
    std::printf("ardrone_link_proxy: %s -> %s (navdata %u, AT %u)%s%s\n", config.listen_ip.c_str(),
                config.drone_ip.c_str(), config.navdata_port, config.at_port, faults_file.empty() ? "" : ", faults ",
                faults_file.c_str());
    std::fflush(stdout);
    double next_report = report_every_s;
    while (!g_stop && (duration_s <= 0 || proxy.elapsedS() < duration_s)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
      if (!start_file.empty() && !proxy.faultsStarted() && std::ifstream(start_file).good()) {
        proxy.startFaults();
        std::printf("ardrone_link_proxy: faults started (%s)\n", start_file.c_str());
        std::fflush(stdout);
      }
      if (report_every_s > 0 && proxy.elapsedS() >= next_report) {
        print(proxy.counters(), proxy.elapsedS());
        next_report += report_every_s;
      }
    }
    const double t = proxy.elapsedS();
    proxy.stop();
    print(proxy.counters(), t);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ardrone_link_proxy: %s\n", e.what());
    return 2;
  }
}
