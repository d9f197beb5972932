#include "pf_tracker/core/ardrone/navdata.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <type_traits>

namespace pf_tracker {
namespace ardrone {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "navdata codec copies little-endian fields directly; port it for big-endian hosts");

namespace {

constexpr const char* kStateBitNames[32] = {
    "flying", "video_enabled", "vision_enabled", "control_algo_angular_rate",
    "altitude_control", "user_start", "command_ack", "camera_ready",
    "travelling", "usb_ready", "navdata_demo", "navdata_bootstrap",
    "motors_problem", "com_lost", "software_fault", "vbat_low",
    "user_emergency_landing", "timer_elapsed", "magneto_needs_calibration", "angles_out_of_range",
    "too_much_wind", "ultrasound_deaf", "cutout_detected", "pic_version_ok",
    "atcodec_thread_on", "navdata_thread_on", "video_thread_on", "acquisition_thread_on",
    "ctrl_watchdog", "adc_watchdog", "com_watchdog", "emergency"};

// One description of each option's layout, used by both the reader and the writer so that the two
// cannot disagree.
struct Reader {
  const std::uint8_t* p;
  template <class T>
  void operator()(T& v) {
    static_assert(std::is_arithmetic<T>::value, "scalar");
    std::memcpy(&v, p, sizeof(T));
    p += sizeof(T);
  }
  template <class T, std::size_t N>
  void operator()(std::array<T, N>& a) {
    std::memcpy(a.data(), p, sizeof(T) * N);
    p += sizeof(T) * N;
  }
};

struct Writer {
  std::uint8_t* p;
  template <class T>
  void operator()(const T& v) {
    std::memcpy(p, &v, sizeof(T));
    p += sizeof(T);
  }
  template <class T, std::size_t N>
  void operator()(const std::array<T, N>& a) {
    std::memcpy(p, a.data(), sizeof(T) * N);
    p += sizeof(T) * N;
  }
};

template <class IO, class D> void layout(IO& io, D& d, std::integral_constant<int, kTagDemo>) {
  io(d.ctrl_state); io(d.vbat_flying_percentage); io(d.theta); io(d.phi); io(d.psi);
  io(d.altitude); io(d.vx); io(d.vy); io(d.vz); io(d.num_frames); io(d.detection_camera_rot);
  io(d.detection_camera_trans); io(d.detection_tag_index); io(d.detection_camera_type);
  io(d.drone_camera_rot); io(d.drone_camera_trans);
}
template <class IO, class D> void layout(IO& io, D& d, std::integral_constant<int, kTagTime>) {
  io(d.time);
}
template <class IO, class D> void layout(IO& io, D& d, std::integral_constant<int, kTagRawMeasures>) {
  io(d.raw_accs); io(d.raw_gyros); io(d.raw_gyros_110); io(d.vbat_raw); io(d.us_debut_echo);
  io(d.us_fin_echo); io(d.us_association_echo); io(d.us_distance_echo); io(d.us_courbe_temps);
  io(d.us_courbe_valeur); io(d.us_courbe_ref); io(d.flag_echo_ini); io(d.nb_echo); io(d.sum_echo);
  io(d.alt_temp_raw); io(d.gradient);
}
template <class IO, class D> void layout(IO& io, D& d, std::integral_constant<int, kTagPhysMeasures>) {
  io(d.accs_temp); io(d.gyro_temp); io(d.phys_accs); io(d.phys_gyros); io(d.alim3V3);
  io(d.vrefEpson); io(d.vrefIDG);
}
template <class IO, class D> void layout(IO& io, D& d, std::integral_constant<int, kTagPwm>) {
  io(d.motor); io(d.sat_motor); io(d.gaz_feed_forward); io(d.gaz_altitude);
  io(d.altitude_integral); io(d.vz_ref); io(d.u_pitch); io(d.u_roll); io(d.u_yaw); io(d.yaw_u_I);
  io(d.u_pitch_planif); io(d.u_roll_planif); io(d.u_yaw_planif); io(d.u_gaz_planif);
  io(d.current_motor); io(d.altitude_prop); io(d.altitude_der);
}
template <class IO, class D> void layout(IO& io, D& d, std::integral_constant<int, kTagAltitude>) {
  io(d.altitude_vision); io(d.altitude_vz); io(d.altitude_ref); io(d.altitude_raw); io(d.obs_accZ);
  io(d.obs_alt); io(d.obs_x); io(d.obs_state); io(d.est_vb); io(d.est_state);
}
template <class IO, class D> void layout(IO& io, D& d, std::integral_constant<int, kTagVisionDetect>) {
  io(d.nb_detected); io(d.type); io(d.xc); io(d.yc); io(d.width); io(d.height); io(d.dist);
  io(d.orientation_angle); io(d.rotation); io(d.translation); io(d.camera_source);
}
template <class IO, class D> void layout(IO& io, D& d, std::integral_constant<int, kTagWatchdog>) {
  io(d.watchdog);
}
template <class IO, class D> void layout(IO& io, D& d, std::integral_constant<int, kTagPressureRaw>) {
  io(d.up); io(d.ut); io(d.temperature); io(d.pressure);
}
template <class IO, class D> void layout(IO& io, D& d, std::integral_constant<int, kTagMagneto>) {
  io(d.mx); io(d.my); io(d.mz); io(d.magneto_raw); io(d.magneto_rectified); io(d.magneto_offset);
  io(d.heading_unwrapped); io(d.heading_gyro_unwrapped); io(d.heading_fusion_unwrapped);
  io(d.magneto_calibration_ok); io(d.magneto_state); io(d.magneto_radius); io(d.error_mean);
  io(d.error_var);
}
template <class IO, class D> void layout(IO& io, D& d, std::integral_constant<int, kTagWindSpeed>) {
  io(d.wind_speed); io(d.wind_angle); io(d.wind_compensation_theta); io(d.wind_compensation_phi);
  io(d.state); io(d.magneto_debug);
}
template <class IO, class D> void layout(IO& io, D& d, std::integral_constant<int, kTagWifi>) {
  io(d.link_quality);
}

// Calls f(tag_constant, optional_member) for every modelled option, in ascending tag order.
template <class N, class F>
void forEachModelled(N& n, F&& f) {
  f(std::integral_constant<int, kTagDemo>(), n.demo);
  f(std::integral_constant<int, kTagTime>(), n.time);
  f(std::integral_constant<int, kTagRawMeasures>(), n.raw_measures);
  f(std::integral_constant<int, kTagPhysMeasures>(), n.phys_measures);
  f(std::integral_constant<int, kTagPwm>(), n.pwm);
  f(std::integral_constant<int, kTagAltitude>(), n.altitude);
  f(std::integral_constant<int, kTagVisionDetect>(), n.vision_detect);
  f(std::integral_constant<int, kTagWatchdog>(), n.watchdog);
  f(std::integral_constant<int, kTagPressureRaw>(), n.pressure_raw);
  f(std::integral_constant<int, kTagMagneto>(), n.magneto);
  f(std::integral_constant<int, kTagWindSpeed>(), n.wind_speed);
  f(std::integral_constant<int, kTagWifi>(), n.wifi);
}

std::uint32_t readU32(const std::uint8_t* p) {
  std::uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}
std::uint16_t readU16(const std::uint8_t* p) {
  std::uint16_t v;
  std::memcpy(&v, p, 2);
  return v;
}

NavdataParseResult fail(NavdataError e, std::size_t offset, std::uint16_t tag = 0,
                        std::uint32_t expected = 0, std::uint32_t actual = 0) {
  NavdataParseResult r;
  r.error = e;
  r.offset = offset;
  r.tag = tag;
  r.expected = expected;
  r.actual = actual;
  return r;
}

}  // namespace

const char* stateBitName(unsigned bit) { return bit < 32 ? kStateBitNames[bit] : "invalid"; }

const char* controlStateName(std::uint16_t major) {
  static constexpr const char* kNames[] = {"DEFAULT",  "INIT",      "LANDED",       "FLYING",
                                           "HOVERING", "TEST",      "TRANS_TAKEOFF", "TRANS_GOTOFIX",
                                           "TRANS_LANDING", "TRANS_LOOPING"};
  return major < 10 ? kNames[major] : "UNKNOWN";
}

std::uint32_t NavdataTime::fromSeconds(double s) {
  if (!std::isfinite(s) || s < 0.0) {
    throw std::invalid_argument("NavdataTime seconds must be finite and >= 0, got " + std::to_string(s));
  }
  const auto whole = static_cast<std::uint32_t>(s);
  auto micro = static_cast<std::uint32_t>(std::lround((s - whole) * 1e6));
  if (micro > 999999u) micro = 999999u;
  return ((whole & 0x7FFu) << 21) | micro;
}

void Navdata::clear() { *this = Navdata(); }

const char* navdataErrorName(NavdataError e) {
  switch (e) {
    case NavdataError::kOk: return "ok";
    case NavdataError::kTooShort: return "too short";
    case NavdataError::kTooLong: return "too long";
    case NavdataError::kBadHeader: return "invalid header";
    case NavdataError::kTruncated: return "truncated";
    case NavdataError::kBadOptionSize: return "bad option size";
    case NavdataError::kDuplicateOption: return "duplicate option";
    case NavdataError::kTrailingBytes: return "bytes after checksum";
    case NavdataError::kBadChecksum: return "bad checksum";
  }
  return "unknown";
}

std::string NavdataParseResult::message() const {
  std::string m = navdataErrorName(error);
  switch (error) {
    case NavdataError::kOk: break;
    case NavdataError::kTooShort:
    case NavdataError::kTooLong:
      m += ": " + std::to_string(actual) + " bytes";
      break;
    case NavdataError::kBadHeader:
      m += ": 0x" + [this] { char b[16]; std::snprintf(b, sizeof b, "%08X", actual); return std::string(b); }();
      break;
    case NavdataError::kTruncated:
      m += tag == kTagChecksum && expected == 0
               ? ": no checksum option before the end of the packet (" + std::to_string(offset) + " bytes)"
               : ": option " + std::to_string(tag) + " at offset " + std::to_string(offset) +
                     " extends beyond the buffer";
      break;
    case NavdataError::kBadOptionSize:
      m += ": option " + std::to_string(tag) + " at offset " + std::to_string(offset) + " has size " +
           std::to_string(actual) + ", expected " + std::to_string(expected);
      break;
    case NavdataError::kDuplicateOption:
      m += ": option " + std::to_string(tag) + " at offset " + std::to_string(offset);
      break;
    case NavdataError::kTrailingBytes:
      m += ": " + std::to_string(actual) + " bytes after offset " + std::to_string(offset);
      break;
    case NavdataError::kBadChecksum:
      m += ": computed " + std::to_string(expected) + ", packet says " + std::to_string(actual);
      break;
  }
  return m;
}

std::uint32_t navdataChecksum(const std::uint8_t* data, std::size_t size) {
  std::uint32_t sum = 0;
  for (std::size_t i = 0; i < size; ++i) sum += data[i];
  return sum;
}

NavdataParseResult parseNavdata(const std::vector<std::uint8_t>& packet, Navdata& out) {
  return parseNavdata(packet.data(), packet.size(), out);
}

NavdataParseResult parseNavdata(const std::uint8_t* data, std::size_t size, Navdata& out) {
  out.clear();
  if (data == nullptr || size < kNavdataHeaderSize) {
    return fail(NavdataError::kTooShort, 0, 0, kNavdataHeaderSize, static_cast<std::uint32_t>(size));
  }
  if (size > kNavdataMaxSize) {
    return fail(NavdataError::kTooLong, 0, 0, kNavdataMaxSize, static_cast<std::uint32_t>(size));
  }
  out.header = readU32(data);
  if (out.header != kNavdataHeader) {
    return fail(NavdataError::kBadHeader, 0, 0, kNavdataHeader, out.header);
  }
  out.state = readU32(data + 4);
  out.sequence = readU32(data + 8);
  out.vision_defined = readU32(data + 12);

  std::uint32_t seen = 0;  // bit per modelled/known tag 0..27, for duplicate detection
  std::size_t off = kNavdataHeaderSize;
  while (true) {
    if (off + kNavdataOptionHeaderSize > size) {
      // Ran out of bytes without meeting the checksum option.
      if (off == size) return fail(NavdataError::kTruncated, off, kTagChecksum);
      return fail(NavdataError::kTruncated, off, 0, 1);
    }
    const std::uint16_t tag = readU16(data + off);
    const std::uint16_t osize = readU16(data + off + 2);
    if (osize < kNavdataOptionHeaderSize) {
      return fail(NavdataError::kBadOptionSize, off, tag, kNavdataOptionHeaderSize, osize);
    }
    if (off + osize > size) return fail(NavdataError::kTruncated, off, tag, 1);
    if (tag == kTagChecksum) {
      if (osize != kNavdataChecksumSize) {
        return fail(NavdataError::kBadOptionSize, off, tag, kNavdataChecksumSize, osize);
      }
      out.checksum = readU32(data + off + 4);
      out.checksum_offset = off;
      const std::uint32_t computed = navdataChecksum(data, off);
      if (off + osize != size) {
        return fail(NavdataError::kTrailingBytes, off + osize, tag, 0,
                    static_cast<std::uint32_t>(size - off - osize));
      }
      if (computed != out.checksum) {
        return fail(NavdataError::kBadChecksum, off, tag, computed, out.checksum);
      }
      return NavdataParseResult{};
    }
    if (tag < kNavdataOptionCount) {
      // Every option may grow at its end except demo, whose size "must be constant" (SDK).
      if (tag == kTagDemo && osize != kNavdataOptionSizes[kTagDemo]) {
        return fail(NavdataError::kBadOptionSize, off, tag, kNavdataOptionSizes[kTagDemo], osize);
      }
      if (seen & (1u << tag)) return fail(NavdataError::kDuplicateOption, off, tag);
      seen |= 1u << tag;
    }
    bool modelled = false;
    forEachModelled(out, [&](auto tag_c, auto& opt) {
      constexpr int kTag = decltype(tag_c)::value;
      if (kTag == tag) {
        modelled = true;
        opt.emplace();
        // Decode min(option, struct) bytes; a shorter option leaves the missing fields zero.
        constexpr std::size_t kStructBytes = kNavdataOptionSizes[kTag] - kNavdataOptionHeaderSize;
        const std::size_t have = osize - kNavdataOptionHeaderSize;
        std::array<std::uint8_t, kStructBytes> scratch{};
        std::memcpy(scratch.data(), data + off + kNavdataOptionHeaderSize, std::min(have, kStructBytes));
        Reader r{scratch.data()};
        layout(r, *opt, tag_c);
        if (osize != kNavdataOptionSizes[kTag]) out.option_size[kTag] = osize;
        if (have > kStructBytes) {
          RawOption tail;
          tail.tag = tag;
          tail.data.assign(data + off + kNavdataOptionHeaderSize + kStructBytes, data + off + osize);
          out.option_tails.push_back(std::move(tail));
        }
      }
    });
    if (!modelled) {
      if (!out.other_options.empty() && out.other_options.back().tag >= tag && tag >= kNavdataOptionCount) {
        return fail(NavdataError::kDuplicateOption, off, tag);
      }
      RawOption raw;
      raw.tag = tag;
      raw.data.assign(data + off + kNavdataOptionHeaderSize, data + off + osize);
      out.other_options.push_back(std::move(raw));
    }
    off += osize;
  }
}

void encodeNavdata(const Navdata& n, std::vector<std::uint8_t>& out) {
  // Compute the size first so the buffer is allocated once.
  std::size_t total = kNavdataHeaderSize + kNavdataChecksumSize;
  auto wireSize = [&n](int tag) -> std::size_t {
    return n.option_size[tag] != 0 ? n.option_size[tag] : kNavdataOptionSizes[tag];
  };
  forEachModelled(n, [&](auto tag_c, const auto& opt) {
    if (opt) total += wireSize(decltype(tag_c)::value);
  });
  for (const auto& o : n.other_options) total += kNavdataOptionHeaderSize + o.data.size();
  if (total > kNavdataMaxSize) {
    throw std::invalid_argument("navdata packet would be " + std::to_string(total) +
                                " bytes, more than the 4096-byte maximum");
  }
  out.assign(total, 0);
  std::uint8_t* p = out.data();
  Writer w{p};
  w(n.header);
  w(n.state);
  w(n.sequence);
  w(n.vision_defined);

  auto writeHeader = [&](std::uint16_t tag, std::size_t size) {
    if (size > 0xFFFF) throw std::invalid_argument("navdata option " + std::to_string(tag) + " too large");
    w(tag);
    w(static_cast<std::uint16_t>(size));
  };
  // Merge modelled options and raw ones in ascending tag order.
  std::size_t raw_i = 0;
  auto flushRawBelow = [&](int limit) {
    while (raw_i < n.other_options.size() && n.other_options[raw_i].tag < limit) {
      const auto& o = n.other_options[raw_i++];
      writeHeader(o.tag, kNavdataOptionHeaderSize + o.data.size());
      if (!o.data.empty()) std::memcpy(w.p, o.data.data(), o.data.size());
      w.p += o.data.size();
    }
  };
  forEachModelled(n, [&](auto tag_c, const auto& opt) {
    constexpr int tag = decltype(tag_c)::value;
    flushRawBelow(tag);
    if (opt) {
      const std::size_t size = wireSize(tag);
      if (size < kNavdataOptionHeaderSize || (tag == kTagDemo && size != kNavdataOptionSizes[kTagDemo])) {
        throw std::invalid_argument("navdata option " + std::to_string(tag) + " cannot have size " +
                                    std::to_string(size));
      }
      writeHeader(tag, size);
      constexpr std::size_t kStructBytes = kNavdataOptionSizes[tag] - kNavdataOptionHeaderSize;
      std::array<std::uint8_t, kStructBytes> scratch{};
      Writer sw{scratch.data()};
      layout(sw, *opt, tag_c);
      const std::size_t body = size - kNavdataOptionHeaderSize;
      std::memcpy(w.p, scratch.data(), std::min(body, kStructBytes));
      if (body > kStructBytes) {
        const std::size_t extra = body - kStructBytes;
        for (const auto& t : n.option_tails) {
          if (t.tag == tag && t.data.size() == extra) std::memcpy(w.p + kStructBytes, t.data.data(), extra);
        }
      }
      w.p += body;
    }
  });
  flushRawBelow(0x10000);
  const std::size_t cks_off = static_cast<std::size_t>(w.p - p);
  const std::uint32_t cks = navdataChecksum(p, cks_off);
  writeHeader(kTagChecksum, kNavdataChecksumSize);
  w(cks);
}

std::vector<std::uint8_t> encodeNavdata(const Navdata& n) {
  std::vector<std::uint8_t> out;
  encodeNavdata(n, out);
  return out;
}

std::vector<std::uint8_t> encodeBootstrapNavdata(std::uint32_t state, std::uint32_t sequence) {
  Navdata n;
  n.state = state | stateMask(kStateNavdataBootstrap);
  n.sequence = sequence;
  n.vision_defined = 0;
  return encodeNavdata(n);
}

RawOption zeroOption(std::uint16_t tag, std::uint16_t size) {
  if (tag >= kNavdataOptionCount) {
    throw std::invalid_argument("zeroOption: tag " + std::to_string(tag) + " is not a firmware option 0..27");
  }
  if (size == 0) size = kNavdataOptionSizes[tag];
  if (size < kNavdataOptionHeaderSize) {
    throw std::invalid_argument("zeroOption: size " + std::to_string(size) + " of tag " + std::to_string(tag) +
                                " is below the 4-byte option header");
  }
  RawOption o;
  o.tag = tag;
  o.data.assign(size - kNavdataOptionHeaderSize, 0);
  return o;
}

namespace {
float finiteOrThrow(const char* field, float v) {
  if (!std::isfinite(v)) {
    throw std::invalid_argument(std::string("navdata ") + field + " must be finite, got " + std::to_string(v));
  }
  return v;
}
}  // namespace

AutonomyNavdata toAutonomyNavdata(const Navdata& n) {
  if (!n.demo) throw std::invalid_argument("navdata has no demo option (bootstrap packet?)");
  const NavdataDemo& d = *n.demo;
  AutonomyNavdata a;
  a.batteryPercent = static_cast<float>(d.vbat_flying_percentage);
  a.state = ctrlMajor(d.ctrl_state);
  a.rotX = finiteOrThrow("demo.phi", d.phi) / 1000.f;
  a.rotY = -finiteOrThrow("demo.theta", d.theta) / 1000.f;
  a.rotZ = -finiteOrThrow("demo.psi", d.psi) / 1000.f;
  a.altd = d.altitude;
  a.vx = finiteOrThrow("demo.vx", d.vx);
  a.vy = -finiteOrThrow("demo.vy", d.vy);
  a.vz = -finiteOrThrow("demo.vz", d.vz);
  if (n.phys_measures) {
    const auto& p = *n.phys_measures;
    a.ax = finiteOrThrow("phys_measures.phys_accs[0]", p.phys_accs[0]) / 1000.f;
    a.ay = -finiteOrThrow("phys_measures.phys_accs[1]", p.phys_accs[1]) / 1000.f;
    a.az = -finiteOrThrow("phys_measures.phys_accs[2]", p.phys_accs[2]) / 1000.f;
    a.gyro_dps = {finiteOrThrow("phys_measures.phys_gyros[0]", p.phys_gyros[0]),
                  -finiteOrThrow("phys_measures.phys_gyros[1]", p.phys_gyros[1]),
                  -finiteOrThrow("phys_measures.phys_gyros[2]", p.phys_gyros[2])};
    a.has_imu = true;
  }
  if (n.magneto) {
    a.magX = n.magneto->mx;
    a.magY = n.magneto->my;
    a.magZ = n.magneto->mz;
  }
  if (n.pressure_raw) {
    a.pressure = n.pressure_raw->pressure;
    a.temp = n.pressure_raw->temperature;
  }
  if (n.wind_speed) {
    a.wind_speed = n.wind_speed->wind_speed;
    a.wind_angle = n.wind_speed->wind_angle;
    a.wind_comp_angle = n.wind_speed->wind_compensation_theta;
  }
  if (n.pwm) a.motor = n.pwm->motor;
  if (n.vision_detect) a.tags_count = std::min<std::uint32_t>(n.vision_detect->nb_detected, 4);
  if (n.time) {
    a.tm = static_cast<float>((n.time->time & 0x1FFFFFu) + (n.time->time >> 21) * 1e6);
  }
  return a;
}

}  // namespace ardrone
}  // namespace pf_tracker
