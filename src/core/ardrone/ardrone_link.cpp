#include "pf_tracker/core/ardrone/ardrone_link.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "pf_tracker/core/ardrone/autonomy_interface.hpp"
#include "pf_tracker/core/util/validation.hpp"

namespace pf_tracker {
namespace ardrone {

namespace {
constexpr double kHoverEpsilon = 1e-6;          // ardrone_autonomy's "all zero" test
constexpr std::uint8_t kSubscribeUnicast[4] = {1, 0, 0, 0};
constexpr double kMaxCommandPeriod_s = 0.03;    // DG: send commands at least every 30 ms

double seconds(ArdroneLink::Clock::duration d) { return std::chrono::duration<double>(d).count(); }
ArdroneLink::Clock::duration fromSeconds(double s) {
  return std::chrono::duration_cast<ArdroneLink::Clock::duration>(std::chrono::duration<double>(s));
}
std::string boolText(bool b) { return b ? "TRUE" : "FALSE"; }
std::string numberText(double v) {
  std::ostringstream o;
  o.precision(9);
  o << v;
  return o.str();
}
}  // namespace

void ArdroneLinkConfig::validate() const {
  Endpoint::parse(drone_ip, at_port, "drone_ip");
  if (navdata_port == 0 || at_port == 0) throw std::invalid_argument("navdata_port and at_port must be > 0");
  requireInRange("command_period_s", command_period_s, 1e-3, kMaxCommandPeriod_s);
  requirePositive("cmd_vel_timeout_s", cmd_vel_timeout_s);
  requireInRange("navdata_timeout_s", navdata_timeout_s, 0.05, 10.0);
  requireInRange("config_ack_timeout_s", config_ack_timeout_s, 0.05, 10.0);
  requireInRange("reset_hold_s", reset_hold_s, 0.05, 10.0);
  requireInRange("euler_angle_max", euler_angle_max_rad, 1e-3, 0.52);
  requireInRange("control_vz_max", control_vz_max_mmps, 200.0, 2000.0);
  requireInRange("control_yaw", control_yaw_radps, 0.7, 6.11);
  requireInRange("altitude_max", altitude_max_mm, 500.0, 10000.0);
}

const char* linkStateName(LinkState s) {
  switch (s) {
    case LinkState::kSubscribing: return "subscribing";
    case LinkState::kConfiguring: return "configuring";
    case LinkState::kConnected: return "connected";
    case LinkState::kLost: return "lost";
  }
  return "unknown";
}

PcmdArgs pcmdFromVelocity(const VelocityCommand& v) {
  requireFinite("cmd_vel.linear.x", v.linear_x);
  requireFinite("cmd_vel.linear.y", v.linear_y);
  requireFinite("cmd_vel.linear.z", v.linear_z);
  requireFinite("cmd_vel.angular.x", v.angular_x);
  requireFinite("cmd_vel.angular.y", v.angular_y);
  requireFinite("cmd_vel.angular.z", v.angular_z);
  auto clamp1 = [](double x) { return static_cast<float>(std::clamp(x, -1.0, 1.0)); };
  PcmdArgs p;
  const bool all_zero = std::abs(v.linear_x) < kHoverEpsilon && std::abs(v.linear_y) < kHoverEpsilon &&
                        std::abs(v.linear_z) < kHoverEpsilon && std::abs(v.angular_x) < kHoverEpsilon &&
                        std::abs(v.angular_y) < kHoverEpsilon && std::abs(v.angular_z) < kHoverEpsilon;
  p.flag = all_zero ? 0 : kPcmdFlagProgressive;
  if (!all_zero) {
    p.roll = clamp1(-v.linear_y);
    p.pitch = clamp1(-v.linear_x);
    p.gaz = clamp1(v.linear_z);
    p.yaw = clamp1(-v.angular_z);
  }
  return p;
}

ArdroneLink::ArdroneLink(const ArdroneLinkConfig& config, NavdataCallback callback)
    : config_(config), callback_(std::move(callback)) {
  config_.validate();
  navdata_ep_ = Endpoint::parse(config_.drone_ip, config_.navdata_port, "drone_ip");
  at_ep_ = Endpoint::parse(config_.drone_ip, config_.at_port, "drone_ip");
  // Ephemeral local ports: several drivers (one per drone) can run on one machine.
  navdata_socket_.bind(Endpoint::parse("0.0.0.0", 0));
  at_socket_.bind(Endpoint::parse("0.0.0.0", 0));
  rx_buffer_.resize(kNavdataMaxSize + 1);
}

ArdroneLink::~ArdroneLink() { stop(); }

void ArdroneLink::start() {
  if (running_.exchange(true)) return;
  thread_ = std::thread([this] { run(); });
}

void ArdroneLink::stop() {
  if (!running_.exchange(false)) return;
  wake_.notify();
  if (thread_.joinable()) thread_.join();
}

bool ArdroneLink::setCommand(const VelocityCommand& v, std::string* error) {
  PcmdArgs p;
  try {
    p = pcmdFromVelocity(v);
  } catch (const std::invalid_argument& e) {
    std::lock_guard<std::mutex> lock(mutex_);
    have_command_ = false;  // hover at once; the bad message does not refresh the timeout
    ++stats_.commands_rejected;
    stats_.last_command_error = e.what();
    if (error != nullptr) *error = e.what();
    wake_.notify();
    return false;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    command_ = p;
    command_stamp_ = Clock::now();
    have_command_ = true;
  }
  wake_.notify();
  return true;
}

void ArdroneLink::takeoff() {
  { std::lock_guard<std::mutex> lock(mutex_); takeoff_ = true; }
  wake_.notify();
}

void ArdroneLink::land() {
  { std::lock_guard<std::mutex> lock(mutex_); takeoff_ = false; }
  wake_.notify();
}

void ArdroneLink::reset() {
  { std::lock_guard<std::mutex> lock(mutex_); reset_requested_ = true; takeoff_ = false; }
  wake_.notify();
}

void ArdroneLink::flatTrim() {
  { std::lock_guard<std::mutex> lock(mutex_); one_shot_queue_.push_back({OneShot::kFtrim, 0, 0, 0.f}); }
  wake_.notify();
}

void ArdroneLink::ledAnimation(int animation, float freq_hz, int duration_s) {
  requireInRange("led animation type", animation, 0, kMaxLedAnimation);
  requirePositive("led animation freq", freq_hz);
  requireNonNegative("led animation duration", duration_s);
  { std::lock_guard<std::mutex> lock(mutex_); one_shot_queue_.push_back({OneShot::kLed, animation, duration_s, freq_hz}); }
  wake_.notify();
}

void ArdroneLink::flightAnimation(int animation, int duration_ms) {
  requireInRange("flight animation type", animation, 0, kMaxFlightAnimation);
  requireNonNegative("flight animation duration", duration_ms);
  // As ARDroneTool / ardrone_autonomy: CONFIG control:flight_anim "id,ms" (with the ACK handshake),
  // 0 ms meaning the SDK's default duration of that animation.
  if (duration_ms == 0) duration_ms = defaultFlightAnimationMs(animation);
  { std::lock_guard<std::mutex> lock(mutex_); one_shot_queue_.push_back({OneShot::kAnim, animation, duration_ms, 0.f}); }
  wake_.notify();
}

LinkStats ArdroneLink::stats() const {
  std::lock_guard<std::mutex> lock(mutex_);
  LinkStats s = stats_;
  s.navdata_age_s = navdata_seen_ ? seconds(Clock::now() - last_navdata_) : -1.0;
  s.command_stale = !have_command_ || Clock::now() - command_stamp_ > fromSeconds(config_.cmd_vel_timeout_s);
  return s;
}

std::map<std::string, std::string> parseConfigDump(const std::string& dump) {
  std::map<std::string, std::string> out;
  std::size_t start = 0;
  while (start < dump.size()) {
    std::size_t end = dump.find_first_of("\n\0", start);
    if (end == std::string::npos) end = dump.size();
    const std::string line = dump.substr(start, end - start);
    start = end + 1;
    const std::size_t eq = line.find(" = ");
    if (eq == std::string::npos || eq == 0) continue;
    std::string value = line.substr(eq + 3);
    if (!value.empty() && value.back() == '\r') value.pop_back();
    out[line.substr(0, eq)] = value;
  }
  return out;
}

bool configValueMatches(const std::string& asked, const std::string& actual) {
  auto upper = [](std::string v) {
    std::transform(v.begin(), v.end(), v.begin(), [](unsigned char c) { return std::toupper(c); });
    return v;
  };
  if (upper(asked) == upper(actual)) return true;
  try {
    std::size_t ua = 0, ub = 0;
    const double a = std::stod(asked, &ua), b = std::stod(actual, &ub);
    if (ua != asked.size() || ub != actual.size()) return false;
    return std::abs(a - b) <= 1e-4 * std::max(1.0, std::abs(a));
  } catch (const std::exception&) {
    return false;
  }
}

void ArdroneLink::queueConfiguration() {
  // Phase 1: navdata_demo alone (CAT_COMMON, applies without ids; it takes the drone out of bootstrap).
  configs_.clear();
  pushed_.clear();
  configs_.push_back({"general:navdata_demo", boolText(config_.navdata_demo)});
  pushed_.push_back(configs_.back());
  ack_phase_ = AckPhase::kIdle;
  phase_ = ConfigPhase::kDemo;
  have_ids_ = false;
  dump_stream_.reset();
}

void ArdroneLink::queueRemainingConfiguration() {
  // CAT_COMMON keys first: control:outdoor makes the firmware load its indoor_* / outdoor_* limit
  // set, overwriting the active limits, so the limits must come after it (ardrone_autonomy's
  // snippet_configure_drone.h order). Then the CAT_USER limits and the CAT_APPLI options mask.
  configs_.push_back({"control:outdoor", boolText(config_.outdoor)});
  configs_.push_back({"control:flight_without_shell", boolText(config_.flight_without_shell)});
  configs_.push_back({"control:altitude_max", std::to_string(std::lround(config_.altitude_max_mm))});
  configs_.push_back({"control:euler_angle_max", numberText(config_.euler_angle_max_rad)});
  configs_.push_back({"control:control_vz_max", numberText(config_.control_vz_max_mmps)});
  configs_.push_back({"control:control_yaw", numberText(config_.control_yaw_radps)});
  configs_.push_back({"general:navdata_options",
                      std::to_string(config_.navdata_demo ? kDemoOptionsMask : kAllOptionsMask)});
  for (const auto& c : configs_) pushed_.push_back(c);
  phase_ = ConfigPhase::kPush;
}

bool ArdroneLink::requestTiltLimit(double euler_angle_max_rad, std::string* error) {
  if (!(euler_angle_max_rad >= 1e-3 && euler_angle_max_rad <= 0.52)) {
    if (error) *error = "euler_angle_max must be in [0.001, 0.52] rad, got " + numberText(euler_angle_max_rad);
    return false;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  tilt_request_rad_ = euler_angle_max_rad;
  return true;
}

void ArdroneLink::restartConfiguration() {
  queueConfiguration();
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.config_verified = false;
  stats_.config_mismatches.clear();
}

void ArdroneLink::startDumpRead(Clock::time_point now) {
  dump_text_.clear();
  dump_ctrl_pending_ = false;
  dump_ctrl_sent_ = Clock::time_point{};
  dump_deadline_ = now + fromSeconds(config_.config_dump_timeout_s);
  try {
    dump_stream_ = std::make_unique<TcpStream>(Endpoint::parse(config_.drone_ip, config_.control_port));
  } catch (const std::exception& e) {
    dump_stream_.reset();
    std::lock_guard<std::mutex> lock(mutex_);
    stats_.config_dump_error = e.what();
  }
}

void ArdroneLink::serviceDumpRead(Clock::time_point now) {
  if (phase_ != ConfigPhase::kReadIds && phase_ != ConfigPhase::kVerify) return;
  if (!dump_stream_) {
    finishDumpRead(false, now);
    return;
  }
  const auto st = dump_stream_->state();
  // Connected: ask for the dump with AT*CTRL=..,4,0 (again every 0.4 s while nothing arrives: UDP).
  if (st == TcpStream::State::kConnected && dump_text_.empty() &&
      (dump_ctrl_sent_ == Clock::time_point{} || now - dump_ctrl_sent_ > fromSeconds(0.4))) {
    dump_ctrl_pending_ = true;
    dump_ctrl_sent_ = now;
  }
  char buf[2048];
  for (int i = 0; i < 16 && dump_text_.size() < 65536; ++i) {
    const long n = dump_stream_->receive(buf, sizeof buf);
    if (n <= 0) break;
    dump_text_.append(buf, static_cast<std::size_t>(n));
  }
  if (dump_text_.find('\0') != std::string::npos) {
    finishDumpRead(true, now);
    return;
  }
  if (st == TcpStream::State::kFailed || now > dump_deadline_) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stats_.config_dump_error = st == TcpStream::State::kFailed
                                     ? dump_stream_->error()
                                     : "no configuration dump within " + numberText(config_.config_dump_timeout_s) + " s";
    }
    finishDumpRead(false, now);
  }
}

void ArdroneLink::finishDumpRead(bool ok, Clock::time_point) {
  dump_stream_.reset();
  const auto dump = ok ? parseConfigDump(dump_text_) : std::map<std::string, std::string>{};
  if (phase_ == ConfigPhase::kReadIds) {
    const auto s = dump.find("custom:session_id"), p = dump.find("custom:profile_id"),
               a = dump.find("custom:application_id");
    have_ids_ = s != dump.end() && p != dump.end() && a != dump.end();
    if (have_ids_) {
      session_id_ = s->second;
      profile_id_ = p->second;
      application_id_ = a->second;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stats_.multiconfig_ids = have_ids_ ? session_id_ + "/" + profile_id_ + "/" + application_id_ : "";
      if (ok) stats_.config_dump_error.clear();
    }
    // The dump request set the ACK bit: the kIdle step clears it with CTRL 5 before the next CONFIG.
    queueRemainingConfiguration();
    return;
  }
  // Read-back: report every key whose value differs from what was asked.
  std::vector<std::string> mismatches;
  if (ok) {
    for (const auto& c : pushed_) {
      const auto it = dump.find(c.key);
      if (it == dump.end()) mismatches.push_back(c.key + ": asked " + c.value + ", missing from the drone's dump");
      else if (!configValueMatches(c.value, it->second)) {
        mismatches.push_back(c.key + ": asked " + c.value + ", drone has " + it->second);
      }
    }
  }
  phase_ = ConfigPhase::kDone;
  configured_once_ = true;
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.config_verified = ok;
  const auto tilt = dump.find("control:euler_angle_max");
  if (ok && tilt != dump.end()) {
    try {
      stats_.euler_angle_max_rad = std::stod(tilt->second);
    } catch (const std::exception&) {
      mismatches.push_back("control:euler_angle_max: unreadable value '" + tilt->second + "' in the dump");
    }
  }
  stats_.config_mismatches = mismatches;
  if (ok) stats_.config_dump_error.clear();
}

void ArdroneLink::subscribe(Clock::time_point now) {
  navdata_socket_.sendTo(navdata_ep_, kSubscribeUnicast, sizeof kSubscribeUnicast);
  last_subscribe_ = now;
  last_sequence_ = 0;  // like the SDK: a new subscription restarts the sequence expectation
  std::lock_guard<std::mutex> lock(mutex_);
  ++stats_.subscriptions_sent;
}

void ArdroneLink::run() {
  const auto period = fromSeconds(config_.command_period_s);
  auto next_tick = Clock::now();
  subscribe(next_tick);
  rate_window_start_ = next_tick;
  while (running_.load()) {
    const auto now0 = Clock::now();
    const int timeout_ms = static_cast<int>(
        std::max<long>(0, std::chrono::duration_cast<std::chrono::milliseconds>(next_tick - now0).count()));
    const int fds[2] = {navdata_socket_.fd(), wake_.fd()};
    bool readable[2] = {false, false};
    try {
      pollReadable(fds, readable, 2, timeout_ms);
    } catch (const std::exception&) {
      // poll failing is not recoverable by waiting; keep ticking so the drone still gets commands
    }
    bool send_now = false;
    if (readable[1]) {
      wake_.drain();
      send_now = true;  // a new command: send at once, not at the next tick
    }
    const auto now = Clock::now();
    if (readable[0]) receiveNavdata(now);
    housekeeping(now);
    if (send_now || now >= next_tick || send_config_now_ || send_ack_now_ || dump_ctrl_pending_) {
      sendControl(now);
      next_tick = now + period;
    }
  }
}

void ArdroneLink::receiveNavdata(Clock::time_point now) {
  for (int i = 0; i < 64; ++i) {  // drain, bounded so commands keep flowing under a flood
    Endpoint from;
    long n = -1;
    try {
      n = navdata_socket_.receive(rx_buffer_.data(), rx_buffer_.size(), &from);
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(mutex_);
      ++stats_.navdata_rejected;
      stats_.last_navdata_error = e.what();
      return;
    }
    if (n < 0) return;
    if (from != navdata_ep_) {  // not our drone's 5554: never parsed, counted (a spoofing attempt shows)
      std::lock_guard<std::mutex> lock(mutex_);
      ++stats_.navdata_foreign;
      stats_.last_foreign_source = from.toString();
      continue;
    }
    const auto size = std::min<std::size_t>(static_cast<std::size_t>(n), rx_buffer_.size());
    const NavdataParseResult r = parseNavdata(rx_buffer_.data(), size, packet_);
    if (!r.ok()) {
      std::lock_guard<std::mutex> lock(mutex_);
      ++stats_.navdata_rejected;
      stats_.last_navdata_error = r.message();
      continue;
    }
    // With the com-watchdog bit set the drone may have restarted its count: like the SDK, reset the
    // sequence expectation (and answer with AT*COMWDG, see sendControl).
    if (packet_.has(kStateComWatchdog)) last_sequence_ = 0;
    if (last_sequence_ != 0 && packet_.sequence <= last_sequence_) {
      std::lock_guard<std::mutex> lock(mutex_);
      ++stats_.navdata_out_of_order;
      continue;
    }
    last_sequence_ = packet_.sequence;
    handlePacket(packet_, now);
  }
}

void ArdroneLink::handlePacket(const Navdata& n, Clock::time_point now) {
  AutonomyNavdata converted;
  bool usable = false;
  if (n.demo) {
    try {
      converted = toAutonomyNavdata(n);
      usable = true;
    } catch (const std::invalid_argument& e) {
      std::lock_guard<std::mutex> lock(mutex_);
      ++stats_.navdata_rejected;
      stats_.last_navdata_error = e.what();
      return;  // a packet with NaN never refreshes the link watchdog
    }
  }
  navdata_seen_ = true;
  last_navdata_ = now;
  ++rate_window_count_;
  drone_state_ = n.state;
  const bool ack = n.has(kStateCommandAck);
  if (n.bootstrap() && phase_ != ConfigPhase::kDemo) {
    // Bootstrap again after the drone had left it: it rebooted. Configure it from the start, and
    // drop START so that a drone now standing on the ground does not take off from a latched takeoff.
    configured_once_ = false;
    restartConfiguration();
    std::lock_guard<std::mutex> lock(mutex_);
    takeoff_ = false;
    ++stats_.drone_reboots;
  } else if (phase_ == ConfigPhase::kDemo && configs_.empty() && ack_phase_ == AckPhase::kIdle) {
    queueConfiguration();
  } else if (phase_ == ConfigPhase::kDone) {
    double tilt = 0.0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      std::swap(tilt, tilt_request_rad_);
      if (tilt > 0.0) stats_.config_verified = false;
    }
    if (tilt > 0.0) {
      // One key, pushed like the rest (CONFIG_IDS first in a multiconfig session), then read back.
      config_.euler_angle_max_rad = tilt;  // a reboot's full configuration keeps it too
      configs_.push_back({"control:euler_angle_max", numberText(tilt)});
      pushed_.assign(1, configs_.back());
      phase_ = ConfigPhase::kPush;
    }
  }
  switch (ack_phase_) {
    case AckPhase::kIdle:
      // A CONFIG goes out only after a packet without the ACK bit: a stale ACK (from the dump
      // request, an earlier CONFIG or another client) is cleared first and never taken as ours.
      if (ack) ack_wanted_ = true;
      else if (!configs_.empty()) send_config_now_ = true;
      break;
    case AckPhase::kWaitAckSet:
      if (ack) {
        configs_.pop_front();
        send_ack_now_ = true;
        ack_phase_ = AckPhase::kWaitAckClear;
      }
      break;
    case AckPhase::kWaitAckClear:
      if (ack) {
        ack_wanted_ = true;  // CTRL 5 again at the next tick, until the drone clears the bit
      } else {
        ack_phase_ = AckPhase::kIdle;
        if (!configs_.empty()) send_config_now_ = true;
      }
      break;
  }
  if (configs_.empty() && ack_phase_ == AckPhase::kIdle && !ack) {
    if (phase_ == ConfigPhase::kDemo) {
      phase_ = ConfigPhase::kReadIds;  // read the multiconfig ids before the keys that need them
      startDumpRead(now);
    } else if (phase_ == ConfigPhase::kPush) {
      phase_ = ConfigPhase::kVerify;  // read the dump back and compare with what was asked
      startDumpRead(now);
    }
  }
  if (reset_active_ && n.has(kStateEmergency) != reset_start_emergency_) reset_active_ = false;
  watchStartBit(n, now);

  {
    std::lock_guard<std::mutex> lock(mutex_);
    stats_.have_navdata = true;
    stats_.drone_state = n.state;
    ++stats_.navdata_accepted;
    if (n.demo) {
      stats_.control_state = ctrlMajor(n.demo->ctrl_state);
      stats_.battery_percent = n.demo->vbat_flying_percentage;
    }
    stats_.configs_pending = configs_.size();
    // Connected once configured, verified and the last ACK (of the read-back's CTRL 4) cleared.
    stats_.state = phase_ == ConfigPhase::kDone && !n.bootstrap() && !ack ? LinkState::kConnected
                                                                        : LinkState::kConfiguring;
  }
  if (usable && callback_) callback_(n, converted);
}

// The drone echoes the REF takeoff bit it obeys as its START bit. If that disagrees with what this
// driver sends for longer than a command round trip (kForeignCommandAfter), another client is
// commanding the drone: reported, not fought (the drone obeys whoever sent last).
void ArdroneLink::watchStartBit(const Navdata& n, Clock::time_point now) {
  constexpr double kForeignCommandAfter_s = 1.0;
  bool wanted;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    wanted = takeoff_;
  }
  const bool drone_start = n.has(kStateUserStart);
  if (drone_start == wanted || n.bootstrap() || n.has(kStateEmergency)) {
    start_mismatch_ = start_mismatch_reported_ = false;
    return;
  }
  if (!start_mismatch_) {
    start_mismatch_ = true;
    start_mismatch_since_ = now;
    return;
  }
  if (!start_mismatch_reported_ && seconds(now - start_mismatch_since_) >= kForeignCommandAfter_s) {
    start_mismatch_reported_ = true;
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.foreign_commands;
    stats_.last_foreign_command = drone_start ? "the drone obeys a takeoff this driver did not send: another client?"
                                              : "the drone obeys a land this driver did not send: another client?";
  }
}

void ArdroneLink::housekeeping(Clock::time_point now) {
  if (seconds(now - rate_window_start_) >= 1.0) {
    std::lock_guard<std::mutex> lock(mutex_);
    stats_.navdata_rate_hz = rate_window_count_ / seconds(now - rate_window_start_);
    rate_window_count_ = 0;
    rate_window_start_ = now;
  }
  const auto silence = fromSeconds(config_.navdata_timeout_s);
  const bool silent = !navdata_seen_ || now - last_navdata_ > silence;
  if (silent) {
    if (now - last_subscribe_ > silence) subscribe(now);
    std::lock_guard<std::mutex> lock(mutex_);
    stats_.state = navdata_seen_ ? LinkState::kLost : LinkState::kSubscribing;
    if (navdata_seen_) stats_.navdata_rate_hz = std::min(stats_.navdata_rate_hz, 1.0 / seconds(now - last_navdata_));
  }
  if (ack_phase_ == AckPhase::kWaitAckSet && now > ack_deadline_) {
    // The ACK did not come: back to idle; the next packet without the ACK bit resends the CONFIG.
    // (Waiting for the ACK to clear has no timeout: CTRL 5 is repeated until it does.)
    ack_phase_ = AckPhase::kIdle;
    std::lock_guard<std::mutex> lock(mutex_);
    ++stats_.config_timeouts;
  }
  serviceDumpRead(now);
  if (reset_active_ && now > reset_deadline_) reset_active_ = false;
}

void ArdroneLink::sendControl(Clock::time_point now) {
  bool takeoff, stale;
  PcmdArgs pcmd;
  std::deque<OneShot> shots;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    takeoff = takeoff_;
    stale = !have_command_ || now - command_stamp_ > fromSeconds(config_.cmd_vel_timeout_s);
    pcmd = stale ? PcmdArgs{} : command_;
    if (reset_requested_) {
      reset_requested_ = false;
      reset_active_ = true;
      reset_start_emergency_ = stateHas(drone_state_, kStateEmergency);
      reset_deadline_ = now + fromSeconds(config_.reset_hold_s);
    }
    shots.swap(one_shot_queue_);
  }
  std::vector<std::string> cmds;
  cmds.push_back(encoder_.ref(takeoff, reset_active_));
  cmds.push_back(encoder_.pcmd(pcmd.flag, pcmd.roll, pcmd.pitch, pcmd.gaz, pcmd.yaw));
  if (stateHas(drone_state_, kStateComWatchdog) && !stateHas(drone_state_, kStateNavdataBootstrap)) {
    cmds.push_back(encoder_.comwdg());
  }
  if (dump_ctrl_pending_) {
    cmds.push_back(encoder_.ctrl(kCtrlCfgGet, 0));
    dump_ctrl_pending_ = false;
  }
  std::uint64_t ack_clears = 0;
  if (send_ack_now_ || ack_wanted_) {
    cmds.push_back(encoder_.ctrl(kCtrlAck, 0));
    send_ack_now_ = ack_wanted_ = false;
    ++ack_clears;
    if (ack_phase_ == AckPhase::kIdle && !configs_.empty()) send_config_now_ = false;
  } else if (send_config_now_ && !configs_.empty()) {
    // Multiconfig: the session's ids before every CONFIG, as ARDroneTool does; without them a drone
    // with an open session silently ignores CAT_USER / CAT_APPLI keys.
    if (have_ids_) cmds.push_back(encoder_.configIds(session_id_, profile_id_, application_id_));
    cmds.push_back(encoder_.config(configs_.front().key, configs_.front().value));
    send_config_now_ = false;
    ack_phase_ = AckPhase::kWaitAckSet;
    ack_deadline_ = now + fromSeconds(config_.config_ack_timeout_s);
  }
  for (const auto& s : shots) {
    switch (s.kind) {
      case OneShot::kFtrim: cmds.push_back(encoder_.ftrim()); break;
      case OneShot::kLed: cmds.push_back(encoder_.led(s.a, s.b, s.c)); break;
      case OneShot::kAnim:
        configs_.push_back({"control:flight_anim", std::to_string(s.a) + "," + std::to_string(s.c)});
        break;
    }
  }
  std::uint64_t sent = 0;
  for (const auto& d : packAtCommands(cmds)) {
    try {
      if (at_socket_.sendTo(at_ep_, d.data(), d.size())) ++sent;
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> lock(mutex_);
      stats_.last_command_error = e.what();
    }
  }
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.at_datagrams_sent += sent;
  stats_.ack_clears_sent += ack_clears;
}

LinkHealth assessLink(const LinkStats& s, double expected_rate_hz) {
  LinkHealth h;
  auto add = [&](const std::string& k, const std::string& v) { h.values.emplace_back(k, v); };
  auto raise = [&](int level, const std::string& what) {
    if (level > h.level) h.level = level;
    if (!h.summary.empty()) h.summary += "; ";
    h.summary += what;
  };
  add("link", linkStateName(s.state));
  add("navdata rate [Hz]", numberText(std::round(s.navdata_rate_hz * 10.0) / 10.0));
  add("navdata age [s]", numberText(s.navdata_age_s));
  add("battery [%]", std::to_string(s.battery_percent));
  add("control state", controlStateName(s.control_state));
  add("navdata accepted", std::to_string(s.navdata_accepted));
  add("navdata rejected", std::to_string(s.navdata_rejected));
  add("last navdata error", s.last_navdata_error);
  add("navdata out of order", std::to_string(s.navdata_out_of_order));
  add("AT datagrams sent", std::to_string(s.at_datagrams_sent));
  add("subscriptions sent", std::to_string(s.subscriptions_sent));
  add("config ACK timeouts", std::to_string(s.config_timeouts));
  add("configs pending", std::to_string(s.configs_pending));
  add("cmd_vel rejected", std::to_string(s.commands_rejected));
  add("last cmd_vel error", s.last_command_error);
  add("cmd_vel stale (hover)", s.command_stale ? "true" : "false");
  std::string bits;
  for (unsigned b = 0; b < 32; ++b) {
    if (stateHas(s.drone_state, static_cast<StateBit>(b))) bits += std::string(bits.empty() ? "" : " ") + stateBitName(b);
  }
  add("state bits", bits);
  add("CTRL 5 (ACK clear) sent", std::to_string(s.ack_clears_sent));
  add("multiconfig ids", s.multiconfig_ids.empty() ? "none read" : s.multiconfig_ids);
  add("config dump error", s.config_dump_error);
  add("config verified", s.config_verified ? "true" : "false");
  std::string mismatches;
  for (const auto& m : s.config_mismatches) mismatches += (mismatches.empty() ? "" : "; ") + m;
  add("config mismatches", mismatches);
  add("drone reboots", std::to_string(s.drone_reboots));
  add("navdata from other sources (ignored)", std::to_string(s.navdata_foreign));
  add("last other source", s.last_foreign_source);
  add("commands from another client", std::to_string(s.foreign_commands));
  add("last foreign command", s.last_foreign_command);
  if (s.foreign_commands > 0) raise(1, s.last_foreign_command);
  if (s.navdata_foreign > 0) raise(1, std::to_string(s.navdata_foreign) + " navdata datagrams from " +
                                          s.last_foreign_source + " (not the drone) ignored");
  switch (s.state) {
    case LinkState::kSubscribing: raise(2, "no navdata from the drone yet"); break;
    case LinkState::kLost: raise(2, "navdata lost, re-subscribing"); break;
    case LinkState::kConfiguring: raise(1, "configuring the drone"); break;
    case LinkState::kConnected:
      if (!s.config_mismatches.empty()) raise(1, "drone did not apply: " + mismatches);
      else if (!s.config_verified) raise(1, "configuration not verified (" + s.config_dump_error + ")");
      break;
  }
  if (s.have_navdata) {
    if (stateHas(s.drone_state, kStateEmergency)) raise(2, "EMERGENCY (motors cut)");
    if (stateHas(s.drone_state, kStateVbatLow)) raise(1, "battery low");
    if (stateHas(s.drone_state, kStateComLost)) raise(1, "drone reports com lost");
    if (stateHas(s.drone_state, kStateMotorsProblem)) raise(2, "motors problem");
    if (s.state == LinkState::kConnected && expected_rate_hz > 0 && s.navdata_rate_hz < 0.5 * expected_rate_hz) {
      raise(1, "navdata rate below half the expected " + numberText(expected_rate_hz) + " Hz");
    }
  }
  if (h.summary.empty()) h.summary = "connected";
  return h;
}

}  // namespace ardrone
}  // namespace pf_tracker
