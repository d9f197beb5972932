#include "pf_tracker/core/sim/ardrone_emulator_core.hpp"

#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "pf_tracker/core/control/frames.hpp"
#include "pf_tracker/core/util/validation.hpp"

namespace pf_tracker {
namespace ardrone {

namespace {
constexpr double kRadToMdeg = 180000.0 / M_PI;
constexpr double kGravity = 9.80665;
constexpr double kIdleDrainFraction = 0.05;  // battery drain with motors off, relative to flight
constexpr double kTakeoffGain = 2.5;          // climb fraction per metre below the target [1/m]
constexpr double kTakeoffTolerance_m = 0.05;
constexpr double kTakeoffSettledSpeed_mps = 0.1;
constexpr double kLandedTolerance_m = 0.01;
constexpr std::uint8_t kHoverPwm = 170;

double secondsBetween(EmulatedDrone::Clock::time_point a, EmulatedDrone::Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}
EmulatedDrone::Clock::duration fromSeconds(double s) {
  return std::chrono::duration_cast<EmulatedDrone::Clock::duration>(std::chrono::duration<double>(s));
}
std::string numberText(double v) {
  std::ostringstream o;
  o.precision(9);
  o << v;
  return o.str();
}
bool parseBool(const std::string& v) { return v == "TRUE" || v == "true" || v == "1"; }
bool parseNumber(const std::string& v, double& out) {
  try {
    std::size_t used = 0;
    out = std::stod(v, &used);
    return used == v.size() && std::isfinite(out);
  } catch (const std::exception&) {
    return false;
  }
}
}  // namespace

void EmulatedDroneConfig::validate() const {
  if (name.empty()) throw std::invalid_argument("emulated drone name must not be empty");
  Endpoint::parse(ip, at_port, ("emulated drone '" + name + "' ip").c_str());
  requireFinite("start_position_W", start_position_W);
  requireFinite("start_yaw", start_yaw_rad);
  requireInRange("command_latency", command_latency_s, 0.0, 2.0);
  requireInRange("takeoff_altitude", takeoff_altitude_m, 0.1, 5.0);
  requirePositive("landing_speed", landing_speed_mps);
  requirePositive("com_watchdog", com_watchdog_s);
  requirePositive("com_lost", com_lost_s);
  requireInRange("battery_start", battery_start_percent, 0.0, 100.0);
  requirePositive("battery_flight_minutes", battery_flight_minutes);
  requireInRange("vbat_low_percent", vbat_low_percent, 0.0, 100.0);
  requireInRange("demo_rate", demo_rate_hz, 1.0, 1000.0);
  requireInRange("full_rate", full_rate_hz, 1.0, 1000.0);
  requireInRange("physics_rate", physics_rate_hz, 20.0, 2000.0);
  requireInRange("wind_gust", wind_gust_mps2, 0.0, 10.0);
  requirePositive("wind_gust_time_constant", wind_gust_time_constant_s);
  dynamics.validate();
  limits.validate();
  link.validate();
}

EmulatedDrone::EmulatedDrone(const EmulatedDroneConfig& config)
    : config_(config),
      dynamics_([&] {
        config.validate();
        DynamicsParams p = config.dynamics;
        p.ground_height_m = config.start_position_W.z();
        return p;
      }(), config.limits),
      limits_(config.limits),
      link_(config.link) {
  navdata_socket_.bind(Endpoint::parse(config_.ip, config_.navdata_port));
  at_socket_.bind(Endpoint::parse(config_.ip, config_.at_port));
  tcp_ = std::make_unique<TcpListener>(Endpoint::parse(config_.ip, config_.control_port));
  ftp_ = std::make_unique<MiniFtpServer>(Endpoint::parse(config_.ip, config_.ftp_port),
                                         std::map<std::string, std::string>{{"version.txt", config_.firmware_version + "\n"}});
  DynamicsState s;
  s.position_W = config_.start_position_W;
  s.yaw_rad = config_.start_yaw_rad;
  dynamics_.reset(s);
  ground_z_m_ = config_.start_position_W.z();
  battery_percent_ = config_.battery_start_percent;
  settings_ = {{"general:num_version_soft", config_.firmware_version},
               {"general:ardrone_name", config_.name},
               {"general:navdata_demo", "FALSE"},
               {"general:navdata_options", std::to_string(kDemoOptionsMask)},
               {"general:com_watchdog", "2"},
               {"control:euler_angle_max", numberText(limits_.euler_angle_max_rad)},
               {"control:control_vz_max", numberText(limits_.control_vz_max_mps * 1000.0)},
               {"control:control_yaw", numberText(limits_.control_yaw_radps)},
               {"control:altitude_max", "3000"},
               {"control:altitude_min", "50"},
               {"control:outdoor", "FALSE"},
               {"control:flight_without_shell", "FALSE"},
               {"control:flight_anim", "0,0"},
               {"leds:leds_anim", "0,0,0"}};
  tx_buffer_.reserve(kNavdataMaxSize);
  wind_rng_.seed(config_.wind_seed);
}

EmulatedDrone::~EmulatedDrone() { stop(); }

void EmulatedDrone::start() {
  if (running_.exchange(true)) return;
  thread_ = std::thread([this] { run(); });
}

void EmulatedDrone::stop() {
  if (!running_.exchange(false)) return;
  wake_.notify();
  if (thread_.joinable()) thread_.join();
}

std::string EmulatedDrone::configDump() const {
  std::string dump;
  for (const auto& kv : settings_) dump += kv.first + " = " + kv.second + "\n";
  return dump;
}

EmulatorSnapshot EmulatedDrone::snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto now = Clock::now();
  EmulatorSnapshot s;
  s.dynamics = dynamics_.state();
  s.drone_state = stateWord();
  s.control_state = control_;
  s.battery_percent = battery_percent_;
  s.subscribed = subscriber_.valid();
  s.pcmd_progressive = rx_progressive_;
  s.pcmd_roll = rx_roll_;
  s.pcmd_pitch = rx_pitch_;
  s.pcmd_gaz = rx_gaz_;
  s.pcmd_yaw = rx_yaw_;
  s.pcmd_age_s = rx_pcmd_seen_ ? secondsBetween(rx_pcmd_time_, now) : -1.0;
  s.hover_since_s = rx_pcmd_seen_ && !rx_progressive_ ? secondsBetween(rx_hover_since_, now) : -1.0;
  s.watchdog_hold = watchdog_hold_;
  s.last_ref = last_ref_;
  s.at_accepted = decoder_.stats().accepted;
  s.at_rejected = decoder_.stats().totalRejected();
  s.navdata_sent = navdata_sent_;
  s.configs_applied = configs_applied_;
  s.ftrims = ftrims_;
  return s;
}

bool EmulatedDrone::airborne() const {
  return control_ == ControlState::kTakingOff || control_ == ControlState::kHovering ||
         control_ == ControlState::kFlying || control_ == ControlState::kLanding;
}

std::uint32_t EmulatedDrone::stateWord() const {
  std::uint32_t s = stateMask(kStateCameraReady) | stateMask(kStatePicVersionOk) |
                    stateMask(kStateAtCodecThreadOn) | stateMask(kStateNavdataThreadOn) |
                    stateMask(kStateVideoThreadOn) | stateMask(kStateAcquisitionThreadOn);
  if (airborne()) s |= stateMask(kStateFlying) | stateMask(kStateAltitudeControl);
  if (start_level_) s |= stateMask(kStateUserStart);
  if (ack_) s |= stateMask(kStateCommandAck);
  if (demo_) s |= stateMask(kStateNavdataDemo);
  if (bootstrap_) s |= stateMask(kStateNavdataBootstrap);
  if (com_lost_bit_) s |= stateMask(kStateComLost);
  if (battery_percent_ < config_.vbat_low_percent) s |= stateMask(kStateVbatLow);
  if (com_watchdog_bit_) s |= stateMask(kStateComWatchdog);
  if (emergency_) s |= stateMask(kStateEmergency);
  return s;
}

void EmulatedDrone::run() {
  const auto physics_period = fromSeconds(1.0 / config_.physics_rate_hz);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    start_time_ = Clock::now();
    last_command_ = start_time_;
    next_navdata_ = start_time_;
  }
  auto last_step = Clock::now();
  auto next_step = last_step + physics_period;
  while (running_.load()) {
    const auto now0 = Clock::now();
    const auto deadline = subscriber_.valid() ? std::min(next_step, next_navdata_) : next_step;
    const int timeout_ms = static_cast<int>(std::max<long>(
        0, std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now0).count()));
    const int fds[5] = {at_socket_.fd(), navdata_socket_.fd(), tcp_->fd(), wake_.fd(), ftp_->fd()};
    bool readable[5] = {false, false, false, false, false};
    try {
      pollReadable(fds, readable, 5, timeout_ms);
    } catch (const std::exception&) {
    }
    if (readable[3]) wake_.drain();
    const auto now = Clock::now();
    std::lock_guard<std::mutex> lock(mutex_);
    if (readable[0]) receiveCommands(now);
    if (readable[1]) receiveSubscriptions();
    serviceTcp();
    ftp_->service();  // cheap non-blocking poll of its sessions every loop (<= 5 ms)
    if (now >= next_step) {
      const double dt = std::min(0.1, secondsBetween(last_step, now));
      if (dt > 0) step(now, dt);
      last_step = now;
      next_step = now + physics_period;
    }
    if (subscriber_.valid() && now >= next_navdata_) {
      sendNavdata(now);
      const double rate = bootstrap_ || demo_ ? config_.demo_rate_hz : config_.full_rate_hz;
      next_navdata_ += fromSeconds(1.0 / rate);
      if (next_navdata_ < now) next_navdata_ = now + fromSeconds(1.0 / rate);
    }
  }
}

void EmulatedDrone::receiveCommands(Clock::time_point now) {
  char buf[2048];
  std::vector<AtCommand> cmds;
  for (int i = 0; i < 64; ++i) {
    long n = -1;
    try {
      n = at_socket_.receive(buf, sizeof buf, nullptr);
    } catch (const std::exception&) {
      return;
    }
    if (n < 0) return;
    if (link_.dropAt()) continue;  // lost on the way (Wi-Fi), never seen by the drone
    cmds.clear();
    // A datagram longer than the buffer was truncated by the kernel: MSG_TRUNC reports its real
    // size, which the decoder rejects as too long (> 1024).
    if (static_cast<std::size_t>(n) > sizeof buf) {
      decoder_.decode(std::string_view(buf, sizeof buf) , cmds);  // counted as too long
      continue;
    }
    decoder_.decode(std::string_view(buf, static_cast<std::size_t>(n)), cmds);
    for (auto& c : cmds) {
      if (c.type == AtType::kPcmd || c.type == AtType::kPcmdMag) {
        const bool progressive = (c.ints[0] & kPcmdFlagProgressive) != 0;
        if (!progressive && (rx_progressive_ || !rx_pcmd_seen_)) rx_hover_since_ = now;
        rx_progressive_ = progressive;
        rx_roll_ = atIntToFloat(c.ints[1]);
        rx_pitch_ = atIntToFloat(c.ints[2]);
        rx_gaz_ = atIntToFloat(c.ints[3]);
        rx_yaw_ = atIntToFloat(c.ints[4]);
        rx_pcmd_time_ = now;
        rx_pcmd_seen_ = true;
      }
      last_due_ = std::max(last_due_, now + fromSeconds(link_.commandDelay(config_.command_latency_s)));
      queue_.push_back({last_due_, std::move(c)});
    }
  }
}

void EmulatedDrone::receiveSubscriptions() {
  std::uint8_t buf[64];
  for (int i = 0; i < 16; ++i) {
    Endpoint from;
    long n = -1;
    try {
      n = navdata_socket_.receive(buf, sizeof buf, &from);
    } catch (const std::exception&) {
      return;
    }
    if (n < 0) return;
    // Any datagram is an idempotent (re)subscription: 01 00 00 00 (SDK), 01 (node-ar-drone), 02 ...
    subscriber_ = from;
    com_lost_bit_ = false;
  }
}

void EmulatedDrone::serviceTcp() {
  for (FileDescriptor c = tcp_->accept(); c.valid(); c = tcp_->accept()) tcp_clients_.push_back(std::move(c));
  char buf[512];
  for (auto it = tcp_clients_.begin(); it != tcp_clients_.end();) {
    const ssize_t n = ::recv(it->get(), buf, sizeof buf, MSG_DONTWAIT);
    if (n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK)) {
      it = tcp_clients_.erase(it);
      continue;
    }
    if (n > 0 && std::string(buf, static_cast<std::size_t>(n)).find("AT*CTRL") != std::string::npos) {
      dump_requested_ = true;  // some clients send the CTRL 4 on the TCP socket itself
    }
    ++it;
  }
  if (dump_requested_ && !tcp_clients_.empty()) {
    std::string dump = configDump();
    dump.push_back('\0');
    for (auto& c : tcp_clients_) {
      [[maybe_unused]] const ssize_t n = ::send(c.get(), dump.data(), dump.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    }
    dump_requested_ = false;
  }
}

void EmulatedDrone::applyConfig(const std::string& key, const std::string& value) {
  double v = 0.0;
  if (key == "general:navdata_demo") {
    demo_ = parseBool(value);
    bootstrap_ = false;  // any navdata_demo CONFIG leaves bootstrap mode
    options_mask_ = demo_ ? kDemoOptionsMask : kAllOptionsMask;
  } else if (key == "general:navdata_options") {
    if (!parseNumber(value, v) || v < 0 || v > 0xFFFFFFFF) return;
    options_mask_ = static_cast<std::uint32_t>(v) & kAllOptionsMask;
  } else if (key == "control:euler_angle_max") {
    if (!parseNumber(value, v) || v <= 0 || v > 0.52) return;
    limits_.euler_angle_max_rad = v;
  } else if (key == "control:control_vz_max") {
    if (!parseNumber(value, v) || v < 200 || v > 2000) return;
    limits_.control_vz_max_mps = v / 1000.0;
  } else if (key == "control:control_yaw") {
    if (!parseNumber(value, v) || v < 0.7 || v > 6.11) return;
    limits_.control_yaw_radps = v;
  }
  settings_[key] = value;
  ++configs_applied_;
  // The dynamics object holds its own copy of the limits: rebuild it keeping the state.
  const DynamicsState s = dynamics_.state();
  const bool hover = dynamics_.hovering();
  DynamicsParams p = config_.dynamics;
  p.ground_height_m = ground_z_m_;
  dynamics_ = DroneDynamics(p, limits_);
  dynamics_.reset(s);
  if (!hover && pcmd_progressive_) dynamics_.setCommand(pcmd_fractions_);
}

void EmulatedDrone::apply(const AtCommand& c, Clock::time_point now) {
  last_command_ = now;
  watchdog_hold_ = false;
  com_lost_bit_ = false;
  switch (c.type) {
    case AtType::kRef: {
      const auto v = static_cast<std::uint32_t>(c.ints[0]);
      last_ref_ = v;
      const bool select = (v & kRefEmergencyBit) != 0;
      start_level_ = (v & kRefTakeoffBit) != 0;
      // SELECT toggles emergency on its 0 -> 1 edge. ARDRONE_PROTOCOL.md suggests "bit 8 = 1 clears"
      // as a level, but the SDK enters emergency by holding SELECT until it sees bit 31: with a
      // command latency a level rule would clear the emergency it has just entered. The edge fits
      // the SDK, node-ar-drone (sets bit 8 while it sees bit 31) and bare REF 256 alike.
      if (select && !select_prev_) {
        if (emergency_) {
          emergency_ = false;  // reset: leave emergency, motors stay off
          control_ = ControlState::kLanded;
        } else {
          emergency_ = true;  // cut the motors
          control_ = ControlState::kDefault;
        }
      }
      select_prev_ = select;
      if (!emergency_) {
        if (start_level_ && control_ == ControlState::kLanded && battery_percent_ > 0.0) {
          control_ = ControlState::kTakingOff;
        } else if (!start_level_ && (control_ == ControlState::kTakingOff || control_ == ControlState::kHovering ||
                                     control_ == ControlState::kFlying)) {
          control_ = ControlState::kLanding;
        }
      }
      break;
    }
    case AtType::kPcmd:
    case AtType::kPcmdMag: {
      const float roll = atIntToFloat(c.ints[1]), pitch = atIntToFloat(c.ints[2]);
      const float gaz = atIntToFloat(c.ints[3]), yaw = atIntToFloat(c.ints[4]);
      if (!std::isfinite(roll) || !std::isfinite(pitch) || !std::isfinite(gaz) || !std::isfinite(yaw)) {
        pcmd_progressive_ = false;  // a malformed command never moves the drone
        break;
      }
      pcmd_progressive_ = (c.ints[0] & kPcmdFlagProgressive) != 0;
      // Back to cmd_vel semantics (ARDRONE_PROTOCOL.md section 6): pitch = -x, roll = -y, yaw = -az.
      pcmd_fractions_.linear_x = -pitch;
      pcmd_fractions_.linear_y = -roll;
      pcmd_fractions_.linear_z = gaz;
      pcmd_fractions_.angular_z = -yaw;
      break;
    }
    case AtType::kConfig:
      applyConfig(c.strings[0], c.strings[1]);
      ack_ = true;
      break;
    case AtType::kCtrl:
      if (c.ints[0] == kCtrlAck) {
        ack_ = false;
      } else if (c.ints[0] == kCtrlCfgGet || c.ints[0] == kCtrlCustomCfgGet) {
        dump_requested_ = true;
        ack_ = true;
      }
      break;
    case AtType::kComwdg:
      com_watchdog_bit_ = false;
      break;
    case AtType::kFtrim:
      if (control_ == ControlState::kLanded) ++ftrims_;
      break;
    case AtType::kLed:
      settings_["leds:leds_anim"] = std::to_string(c.ints[0]) + "," + std::to_string(c.ints[1]) + "," +
                                    std::to_string(c.ints[2]);
      break;
    case AtType::kAnim:
      settings_["control:flight_anim"] = std::to_string(c.ints[0]) + "," + std::to_string(c.ints[1]);
      break;
    default:
      break;  // CALIB, CONFIG_IDS and unknown commands are accepted and ignored
  }
}

void EmulatedDrone::step(Clock::time_point now, double dt) {
  while (!queue_.empty() && queue_.front().due <= now) {
    apply(queue_.front().command, now);
    queue_.pop_front();
  }
  const double silence = secondsBetween(last_command_, now);
  if (silence > config_.com_watchdog_s) {
    com_watchdog_bit_ = true;
    watchdog_hold_ = airborne();
  }
  if (silence > config_.com_lost_s) com_lost_bit_ = true;

  DynamicsState s = dynamics_.state();
  const double height = s.position_W.z() - ground_z_m_;
  if (emergency_) {
    // Motors cut: free fall to the ground, then rest.
    if (height > 0.0 || s.velocity_W.norm() > 0.0) {
      s.velocity_W.z() -= kGravity * dt;
      s.position_W += s.velocity_W * dt;
      if (s.position_W.z() <= ground_z_m_) {
        s.position_W.z() = ground_z_m_;
        s.velocity_W.setZero();
      }
      s.roll_rad = s.pitch_rad = s.yaw_rate_radps = 0.0;
      dynamics_.reset(s);
    }
  } else if (control_ == ControlState::kLanded || control_ == ControlState::kDefault) {
    // On the ground nothing moves.
  } else {
    if (config_.wind_gust_mps2 > 0.0) {
      // Ornstein-Uhlenbeck gusts: stationary standard deviation wind_gust_mps2 per horizontal axis.
      std::normal_distribution<double> normal(0.0, 1.0);
      const double tau = config_.wind_gust_time_constant_s;
      const double kick = config_.wind_gust_mps2 * std::sqrt(2.0 * dt / tau);
      for (int axis = 0; axis < 2; ++axis) wind_W_[axis] += -wind_W_[axis] / tau * dt + kick * normal(wind_rng_);
      dynamics_.setDisturbance(wind_W_);
    }
    CommandFractions cmd;
    if (control_ == ControlState::kTakingOff) {
      // Climb with the vertical lag anticipated (stopping distance vz / k) so it does not overshoot.
      const double error_m = config_.takeoff_altitude_m - height;
      const double stopping_m = s.velocity_W.z() / config_.dynamics.vertical_rate_per_s;
      cmd.linear_z = std::clamp(kTakeoffGain * (error_m - stopping_m), 0.05, 1.0);
      dynamics_.setCommand(cmd);
      if (error_m < kTakeoffTolerance_m && std::abs(s.velocity_W.z()) < kTakeoffSettledSpeed_mps) {
        control_ = ControlState::kHovering;
        dynamics_.setHover();
      }
    } else if (control_ == ControlState::kLanding) {
      cmd.linear_z = -std::min(1.0, config_.landing_speed_mps / limits_.control_vz_max_mps);
      dynamics_.setCommand(cmd);
    } else if (watchdog_hold_ || !pcmd_progressive_ || pcmd_fractions_.isHover()) {
      dynamics_.setHover();
      control_ = ControlState::kHovering;
    } else {
      dynamics_.setCommand(pcmd_fractions_);
      control_ = ControlState::kFlying;
    }
    dynamics_.step(dt);
    const double h = dynamics_.state().position_W.z() - ground_z_m_;
    if (control_ == ControlState::kLanding && h <= kLandedTolerance_m) {
      control_ = ControlState::kLanded;
      DynamicsState landed = dynamics_.state();
      landed.position_W.z() = ground_z_m_;
      landed.velocity_W.setZero();
      landed.roll_rad = landed.pitch_rad = landed.yaw_rate_radps = 0.0;
      dynamics_.reset(landed);
      dynamics_.setHover();
    }
  }
  const double drain_per_s = 100.0 / (config_.battery_flight_minutes * 60.0);
  battery_percent_ = std::max(0.0, battery_percent_ - drain_per_s * dt * (airborne() ? 1.0 : kIdleDrainFraction));
  if (battery_percent_ <= 0.0 && (control_ == ControlState::kHovering || control_ == ControlState::kFlying)) {
    control_ = ControlState::kLanding;  // empty battery: the firmware lands
  }
}

void EmulatedDrone::sendNavdata(Clock::time_point now) {
  const std::uint32_t state = stateWord();
  ++navdata_sequence_;
  if (bootstrap_) {
    tx_buffer_ = encodeBootstrapNavdata(state, navdata_sequence_);
  } else {
    Navdata& n = packet_;
    n = Navdata();
    n.state = state;
    n.sequence = navdata_sequence_;
    n.vision_defined = 0;
    // What the drone reports: its state with the configured sensor noise (zero by default).
    DynamicsState s = dynamics_.state();
    s.velocity_W += Eigen::Vector3d(link_.velocityNoise(), link_.velocityNoise(), link_.velocityNoise());
    s.roll_rad += link_.attitudeNoise();
    s.pitch_rad += link_.attitudeNoise();
    s.yaw_rad += link_.attitudeNoise();
    const Eigen::Vector3d v_B = worldToBody(s.velocity_W, s.yaw_rad);
    const double height_m = s.position_W.z() - ground_z_m_ + link_.altitudeNoise();
    auto want = [&](int tag) { return (options_mask_ & (1u << tag)) != 0; };
    if (want(kTagDemo)) {
      NavdataDemo d;
      d.ctrl_state = makeCtrlState(control_, watchdog_hold_ ? 8 : 0);
      d.vbat_flying_percentage = static_cast<std::uint32_t>(std::lround(battery_percent_));
      d.theta = static_cast<float>(-s.pitch_rad * kRadToMdeg);  // raw: nose up positive
      d.phi = static_cast<float>(s.roll_rad * kRadToMdeg);      // raw: right side down positive
      d.psi = static_cast<float>(-s.yaw_rad * kRadToMdeg);      // raw: clockwise positive
      d.altitude = static_cast<std::int32_t>(std::lround(height_m * 1000.0));
      d.vx = static_cast<float>(v_B.x() * 1000.0);   // forward
      d.vy = static_cast<float>(-v_B.y() * 1000.0);  // right
      d.vz = static_cast<float>(-v_B.z() * 1000.0);  // down
      d.detection_camera_type = 3;
      n.demo = d;
    }
    if (want(kTagTime)) n.time = NavdataTime{NavdataTime::fromSeconds(secondsBetween(start_time_, now))};
    if (want(kTagRawMeasures)) {
      NavdataRawMeasures r;
      r.vbat_raw = static_cast<std::uint32_t>(10500 + 20 * battery_percent_);  // 3S LiPo, 10.5..12.5 V
      r.alt_temp_raw = static_cast<std::int32_t>(std::lround(height_m * 1000.0));
      n.raw_measures = r;
    }
    if (want(kTagPhysMeasures)) {
      const Eigen::Vector3d a_B = worldToBody(dynamics_.acceleration_W(), s.yaw_rad);
      NavdataPhysMeasures p;
      p.accs_temp = 45.0f;
      p.phys_accs = {static_cast<float>(a_B.x() / kGravity * 1000.0), static_cast<float>(-a_B.y() / kGravity * 1000.0),
                     static_cast<float>(-(a_B.z() + kGravity) / kGravity * 1000.0)};
      p.phys_gyros = {0.f, 0.f, static_cast<float>(-s.yaw_rate_radps * 180.0 / M_PI)};
      n.phys_measures = p;
    }
    if (want(kTagPwm)) {
      NavdataPwm p;
      const std::uint8_t pwm = airborne() && !emergency_ ? kHoverPwm : 0;
      p.motor = {pwm, pwm, pwm, pwm};
      n.pwm = p;
    }
    if (want(kTagAltitude)) {
      NavdataAltitude a;
      a.altitude_vision = a.altitude_raw = a.altitude_ref = static_cast<std::int32_t>(std::lround(height_m * 1000.0));
      a.altitude_vz = static_cast<float>(s.velocity_W.z() * 1000.0);
      n.altitude = a;
    }
    if (want(kTagVisionDetect)) n.vision_detect = NavdataVisionDetect{};
    if (want(kTagWatchdog)) n.watchdog = NavdataWatchdog{};
    if (want(kTagPressureRaw)) {
      NavdataPressureRaw p;
      p.pressure = static_cast<std::int32_t>(std::lround(101325.0 - 12.0 * s.position_W.z()));
      p.temperature = 250;
      n.pressure_raw = p;
    }
    if (want(kTagMagneto)) {
      NavdataMagneto m;
      m.heading_fusion_unwrapped = m.heading_unwrapped = static_cast<float>(-s.yaw_rad * 180.0 / M_PI);
      m.magneto_calibration_ok = 1;
      n.magneto = m;
    }
    if (want(kTagWindSpeed)) n.wind_speed = NavdataWindSpeed{};
    if (want(kTagWifi)) n.wifi = NavdataWifi{};
    for (std::uint16_t tag = 0; tag < kNavdataOptionCount; ++tag) {
      const bool modelled = tag == kTagDemo || tag == kTagTime || tag == kTagRawMeasures ||
                            tag == kTagPhysMeasures || tag == kTagPwm || tag == kTagAltitude ||
                            tag == kTagVisionDetect || tag == kTagWatchdog || tag == kTagPressureRaw ||
                            tag == kTagMagneto || tag == kTagWindSpeed || tag == kTagWifi;
      if (!modelled && want(tag)) n.other_options.push_back(zeroOption(tag));
    }
    encodeNavdata(n, tx_buffer_);
  }
  if (link_.dropNavdata()) return;  // lost on the way (Wi-Fi)
  try {
    if (navdata_socket_.sendTo(subscriber_, tx_buffer_.data(), tx_buffer_.size())) ++navdata_sent_;
  } catch (const std::exception&) {
  }
}

}  // namespace ardrone
}  // namespace pf_tracker
