#include "pf_tracker/core/faults/link_fault_proxy.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace pf_tracker {
namespace faults {

namespace {
constexpr std::size_t kMaxDatagram = 65536;
constexpr int kIdlePollMs = 50;  // the longest sleep when nothing is queued (stop() also wakes)
}  // namespace

void LinkFaultProxyConfig::validate() const {
  ardrone::Endpoint::parse(listen_ip, navdata_port, "LinkFaultProxyConfig.listen_ip");
  ardrone::Endpoint::parse(drone_ip, navdata_port, "LinkFaultProxyConfig.drone_ip");
  if (listen_ip == drone_ip) {
    throw std::invalid_argument("LinkFaultProxyConfig: listen_ip and drone_ip are both " + listen_ip +
                                " (the proxy would talk to itself)");
  }
  if (navdata_port == 0 || at_port == 0 || navdata_port == at_port) {
    throw std::invalid_argument("LinkFaultProxyConfig: navdata_port and at_port must be distinct and non-zero");
  }
  if (relay_control && control_port == 0) {
    throw std::invalid_argument("LinkFaultProxyConfig: control_port must be non-zero (or relay_control false)");
  }
  at.validate("LinkFaultProxyConfig.at");
  navdata.validate("LinkFaultProxyConfig.navdata");
  uplink.validate("LinkFaultProxyConfig.uplink");
}

namespace {

std::string yamlSection(const YAML::Node& root, const char* key) {
  return root[key] ? YAML::Dump(root[key]) : std::string();
}

}  // namespace

void readLinkFaultsYaml(const std::string& yaml_text, const std::string& where, LinkFaultProxyConfig& config) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(where + ": not valid YAML (" + e.what() + ")");
  }
  if (!root || root.IsNull()) return;
  if (!root.IsMap()) throw std::invalid_argument(where + ": must be a mapping with keys all, at, navdata, uplink");
  for (const auto& kv : root) {
    if (!kv.first.IsScalar()) throw std::invalid_argument(where + ": keys must be plain names");
    const std::string key = kv.first.as<std::string>();
    if (key != "all" && key != "at" && key != "navdata" && key != "uplink") {
      throw std::invalid_argument(where + ": unknown key '" + key + "' (expected all, at, navdata, uplink)");
    }
  }
  // `all` is the schedule of every channel unless the channel has its own; seeds differ per channel
  // so that the three streams are independent.
  const std::string all = yamlSection(root, "all");
  const char* names[3] = {"at", "navdata", "uplink"};
  LinkFaultSchedule* schedules[3] = {&config.at, &config.navdata, &config.uplink};
  for (int i = 0; i < 3; ++i) {
    const std::string own = yamlSection(root, names[i]);
    if (own.empty() && all.empty()) continue;
    *schedules[i] = parseLinkFaultSchedule(own.empty() ? all : own, where + "." + (own.empty() ? "all" : names[i]));
    if (own.empty()) schedules[i]->seed += static_cast<std::uint32_t>(i);
  }
}

namespace {
const LinkFaultProxyConfig& validated(const LinkFaultProxyConfig& c) {
  c.validate();
  return c;
}
}  // namespace

LinkFaultProxy::LinkFaultProxy(const LinkFaultProxyConfig& config)
    : config_(validated(config)),
      drone_at_(ardrone::Endpoint::parse(config.drone_ip, config.at_port)),
      drone_navdata_(ardrone::Endpoint::parse(config.drone_ip, config.navdata_port)),
      at_model_(config.at),
      navdata_model_(config.navdata),
      uplink_model_(config.uplink) {
  at_listen_.bind(ardrone::Endpoint::parse(config.listen_ip, config.at_port));
  navdata_listen_.bind(ardrone::Endpoint::parse(config.listen_ip, config.navdata_port));
  // Upstream sockets on every interface, ephemeral ports (a real drone is on another interface than
  // the loopback the driver talks to): the drone answers navdata to the subscription's source.
  upstream_at_.bind(ardrone::Endpoint::parse("0.0.0.0", 0));
  upstream_navdata_.bind(ardrone::Endpoint::parse("0.0.0.0", 0));
  if (config_.relay_control) {
    control_relay_ = std::make_unique<TcpRelay>(ardrone::Endpoint::parse(config_.listen_ip, config_.control_port),
                                                ardrone::Endpoint::parse(config_.drone_ip, config_.control_port));
  }
}

LinkFaultProxy::~LinkFaultProxy() { stop(); }

void LinkFaultProxy::start() {
  if (running_.exchange(true)) return;
  if (!config_.wait_for_start) startFaults();
  if (control_relay_) control_relay_->start();
  thread_ = std::thread(&LinkFaultProxy::run, this);
}

void LinkFaultProxy::startFaults() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (faults_started_) return;
  start_ = std::chrono::steady_clock::now();
  faults_started_ = true;
}

void LinkFaultProxy::stop() {
  if (!running_.exchange(false)) return;
  if (control_relay_) control_relay_->stop();
  wake_.notify();
  if (thread_.joinable()) thread_.join();
}

double LinkFaultProxy::now() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

double LinkFaultProxy::elapsedS() const { return faults_started_ ? now() : 0.0; }

LinkFaultProxyCounters LinkFaultProxy::counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  LinkFaultProxyCounters c{at_model_.counters(), navdata_model_.counters(), uplink_model_.counters(), {}};
  if (control_relay_) c.control = control_relay_->counters();
  return c;
}

void LinkFaultProxy::run() {
  std::vector<std::uint8_t> buffer(kMaxDatagram);
  std::vector<std::vector<std::uint8_t>> due;
  const int fds[4] = {at_listen_.fd(), navdata_listen_.fd(), upstream_navdata_.fd(), wake_.fd()};
  while (running_) {
    // Sleep until the next queued delivery (rounded up to the next millisecond) or a datagram.
    double next = -1.0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      for (const LinkFaultModel* m : {&at_model_, &navdata_model_, &uplink_model_}) {
        const double d = m->nextDueS();
        if (d >= 0 && (next < 0 || d < next)) next = d;
      }
    }
    int timeout_ms = kIdlePollMs;
    if (next >= 0) timeout_ms = std::clamp(static_cast<int>(std::ceil((next - now()) * 1000.0)), 0, kIdlePollMs);
    bool readable[4] = {false, false, false, false};
    ardrone::pollReadable(fds, readable, 4, timeout_ms);
    if (readable[3]) wake_.drain();

    std::lock_guard<std::mutex> lock(mutex_);
    const bool faulty = faults_started_;  // before the faults start, datagrams pass untouched
    ardrone::Endpoint from;
    long n;
    while ((n = at_listen_.receive(buffer.data(), buffer.size(), &from)) >= 0) {
      if (!faulty) upstream_at_.sendTo(drone_at_, buffer.data(), static_cast<std::size_t>(n));
      else at_model_.onDatagram(now(), buffer.data(), static_cast<std::size_t>(n));
    }
    while ((n = navdata_listen_.receive(buffer.data(), buffer.size(), &from)) >= 0) {
      client_navdata_ = from;  // the client may re-subscribe from a new port: follow it
      if (!faulty) upstream_navdata_.sendTo(drone_navdata_, buffer.data(), static_cast<std::size_t>(n));
      else uplink_model_.onDatagram(now(), buffer.data(), static_cast<std::size_t>(n));
    }
    while ((n = upstream_navdata_.receive(buffer.data(), buffer.size(), &from)) >= 0) {
      if (from != drone_navdata_) continue;  // only the drone's navdata goes back to the client
      if (!faulty) navdata_listen_.sendTo(client_navdata_, buffer.data(), static_cast<std::size_t>(n));
      else navdata_model_.onDatagram(now(), buffer.data(), static_cast<std::size_t>(n));
    }
    if (!faulty) continue;

    const double t = now();
    due.clear();
    at_model_.popDue(t, due);
    for (const auto& d : due) upstream_at_.sendTo(drone_at_, d.data(), d.size());
    due.clear();
    uplink_model_.popDue(t, due);
    for (const auto& d : due) upstream_navdata_.sendTo(drone_navdata_, d.data(), d.size());
    due.clear();
    navdata_model_.popDue(t, due);
    if (client_navdata_.valid()) {
      for (const auto& d : due) navdata_listen_.sendTo(client_navdata_, d.data(), d.size());
    }
  }
}

}  // namespace faults
}  // namespace pf_tracker
