#include "pf_tracker/core/ardrone/navdata.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>

using namespace pf_tracker::ardrone;

namespace {

const char* kFixture = PF_SOURCE_DIR "/../shared/data/navdata.bin";

bool loadFixture(std::vector<std::uint8_t>& out) {
  std::ifstream f(kFixture, std::ios::binary);
  if (!f) return false;
  out.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  return true;
}

#define LOAD_FIXTURE_OR_SKIP(buf)                                                          \
  std::vector<std::uint8_t> buf;                                                           \
  if (!loadFixture(buf)) GTEST_SKIP() << "real navdata capture not found at " << kFixture \
                                      << " (the ../shared/data folder is absent)";

}  // namespace

TEST(NavdataFixture, ParsesToEveryDocumentedValue) {
  LOAD_FIXTURE_OR_SKIP(buf);
  ASSERT_EQ(buf.size(), 2120u);
  Navdata n;
  const auto r = parseNavdata(buf, n);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(n.header, 0x55667788u);
  EXPECT_EQ(n.state, 0x4F8000D0u);
  EXPECT_EQ(n.sequence, 300711u);
  EXPECT_EQ(n.vision_defined, 1u);
  // State flags by name.
  for (unsigned b = 0; b < 32; ++b) {
    const bool expected = b == 4 || b == 6 || b == 7 || b == 23 || (b >= 24 && b <= 27) || b == 30;
    EXPECT_EQ(stateHas(n.state, static_cast<StateBit>(b)), expected) << stateBitName(b);
  }
  EXPECT_FALSE(n.has(kStateFlying));
  EXPECT_FALSE(n.has(kStateEmergency));
  EXPECT_FALSE(n.bootstrap());
  EXPECT_TRUE(n.has(kStateComWatchdog));
  EXPECT_STREQ(stateBitName(30), "com_watchdog");
  // Checksum option at offset 2112, value 46179.
  EXPECT_EQ(n.checksum_offset, 2112u);
  EXPECT_EQ(n.checksum, 46179u);
  // Demo.
  ASSERT_TRUE(n.demo.has_value());
  EXPECT_EQ(n.demo->ctrl_state, 0x00020000u);
  EXPECT_EQ(ctrlMajor(n.demo->ctrl_state), static_cast<std::uint16_t>(ControlState::kLanded));
  EXPECT_EQ(n.demo->vbat_flying_percentage, 50u);
  EXPECT_EQ(n.demo->theta, 2974.0f);
  EXPECT_EQ(n.demo->phi, 550.0f);
  EXPECT_EQ(n.demo->psi, 1933.0f);
  EXPECT_EQ(n.demo->altitude, 0);
  EXPECT_EQ(n.demo->vx, 0.0585307739675045f);
  EXPECT_EQ(n.demo->vy, -0.8817979097366333f);
  EXPECT_EQ(n.demo->vz, 0.0f);
  EXPECT_EQ(n.demo->num_frames, 0u);
  EXPECT_EQ(n.demo->detection_camera_type, 3u);
  EXPECT_EQ(n.demo->drone_camera_trans[2], -243.0f);
  // Time: 362979.125 ms.
  ASSERT_TRUE(n.time.has_value());
  EXPECT_NEAR(n.time->seconds() * 1000.0, 362979.125, 1e-6);
  // Raw measures.
  ASSERT_TRUE(n.raw_measures.has_value());
  EXPECT_EQ(n.raw_measures->raw_accs[0], 2040);
  EXPECT_EQ(n.raw_measures->raw_accs[1], 2036);
  EXPECT_EQ(n.raw_measures->raw_accs[2], 2528);
  EXPECT_EQ(n.raw_measures->raw_gyros[0], -23);
  EXPECT_EQ(n.raw_measures->raw_gyros[1], 15);
  EXPECT_EQ(n.raw_measures->raw_gyros[2], 0);
  EXPECT_EQ(n.raw_measures->vbat_raw, 11686u);
  EXPECT_EQ(n.raw_measures->alt_temp_raw, 243);
  // Phys measures.
  ASSERT_TRUE(n.phys_measures.has_value());
  EXPECT_NEAR(n.phys_measures->accs_temp, 45.3093, 1e-4);
  EXPECT_NEAR(n.phys_measures->phys_accs[0], 80.297, 1e-3);
  EXPECT_NEAR(n.phys_measures->phys_accs[1], -33.319, 1e-3);
  EXPECT_NEAR(n.phys_measures->phys_accs[2], -942.528, 1e-3);
  // Altitude option.
  ASSERT_TRUE(n.altitude.has_value());
  EXPECT_EQ(n.altitude->altitude_vision, 243);
  EXPECT_EQ(n.altitude->altitude_raw, 243);
  // Pressure, magneto, watchdog, wifi.
  ASSERT_TRUE(n.pressure_raw.has_value());
  EXPECT_EQ(n.pressure_raw->up, 39148);
  EXPECT_EQ(n.pressure_raw->ut, 32556);
  EXPECT_EQ(n.pressure_raw->temperature, 435);
  EXPECT_EQ(n.pressure_raw->pressure, 101586);
  ASSERT_TRUE(n.magneto.has_value());
  EXPECT_EQ(n.magneto->mx, 30);
  EXPECT_EQ(n.magneto->my, -56);
  EXPECT_EQ(n.magneto->mz, 80);
  EXPECT_NEAR(n.magneto->heading_fusion_unwrapped, 1.93336, 1e-5);
  ASSERT_TRUE(n.watchdog.has_value());
  EXPECT_EQ(n.watchdog->watchdog, 4822);
  ASSERT_TRUE(n.wifi.has_value());
  // The SDK field is raw 0 here; node-ar-drone (whose README value is quoted) reports 1 - raw = 1.
  EXPECT_EQ(n.wifi->link_quality, 0u);
  EXPECT_EQ(1u - n.wifi->link_quality, 1u);
  EXPECT_TRUE(n.pwm.has_value());
  EXPECT_TRUE(n.wind_speed.has_value());
  EXPECT_TRUE(n.vision_detect.has_value());
  // The 16 options we do not model are kept raw, in tag order, at their exact sizes.
  ASSERT_EQ(n.other_options.size(), 28u - 12u);
  for (std::size_t i = 1; i < n.other_options.size(); ++i) {
    EXPECT_LT(n.other_options[i - 1].tag, n.other_options[i].tag);
  }
  for (const auto& o : n.other_options) {
    EXPECT_EQ(o.data.size() + 4, kNavdataOptionSizes[o.tag]) << "tag " << o.tag;
  }
}

TEST(NavdataFixture, AutonomyConversion) {
  LOAD_FIXTURE_OR_SKIP(buf);
  Navdata n;
  ASSERT_TRUE(parseNavdata(buf, n).ok());
  const AutonomyNavdata a = toAutonomyNavdata(n);
  EXPECT_EQ(a.batteryPercent, 50.f);
  EXPECT_EQ(a.state, 2u);
  EXPECT_FLOAT_EQ(a.rotX, 0.55f);
  EXPECT_FLOAT_EQ(a.rotY, -2.974f);
  EXPECT_FLOAT_EQ(a.rotZ, -1.933f);
  EXPECT_FLOAT_EQ(a.vy, 0.8817979097366333f);
  EXPECT_NEAR(a.az, 0.942528, 1e-5);  // z negated: +g when resting
  EXPECT_NEAR(a.ay, 0.033319, 1e-5);
  EXPECT_EQ(a.magY, -56);
  EXPECT_EQ(a.pressure, 101586);
  EXPECT_NEAR(a.tm, 362979125.0f, 64.f);
  EXPECT_TRUE(a.has_imu);
}

TEST(NavdataFixture, FlippingByte23FailsTheChecksum) {
  LOAD_FIXTURE_OR_SKIP(buf);
  buf[23] ^= 0x01;
  Navdata n;
  const auto r = parseNavdata(buf, n);
  EXPECT_EQ(r.error, NavdataError::kBadChecksum) << r.message();
  EXPECT_NE(r.message().find("checksum"), std::string::npos);
  EXPECT_EQ(r.actual, 46179u);
}

TEST(NavdataFixture, CuttingEightBytesIsTruncated) {
  LOAD_FIXTURE_OR_SKIP(buf);
  buf.resize(buf.size() - 8);
  Navdata n;
  const auto r = parseNavdata(buf, n);
  EXPECT_EQ(r.error, NavdataError::kTruncated) << r.message();
  EXPECT_NE(r.message().find("truncated"), std::string::npos);
  // Any shorter cut lands inside an option and is truncated too.
  for (std::size_t cut = 9; cut < 200; cut += 7) {
    std::vector<std::uint8_t> shorter(buf.begin(), buf.end() - static_cast<long>(cut));
    const auto rr = parseNavdata(shorter, n);
    EXPECT_EQ(rr.error, NavdataError::kTruncated) << "cut " << cut << ": " << rr.message();
  }
}

TEST(NavdataFixture, ParseEncodeIsByteExact) {
  LOAD_FIXTURE_OR_SKIP(buf);
  Navdata n;
  ASSERT_TRUE(parseNavdata(buf, n).ok());
  EXPECT_EQ(encodeNavdata(n), buf);
}

TEST(Navdata, InvalidHeaderAndTooShort) {
  Navdata n;
  const std::vector<std::uint8_t> four = {1, 2, 3, 4};
  EXPECT_EQ(parseNavdata(four, n).error, NavdataError::kTooShort);
  std::vector<std::uint8_t> pkt = encodeBootstrapNavdata(0, 1);
  pkt[0] = 0x89;
  const auto r = parseNavdata(pkt, n);
  EXPECT_EQ(r.error, NavdataError::kBadHeader);
  EXPECT_NE(r.message().find("invalid header"), std::string::npos);
  EXPECT_EQ(parseNavdata(nullptr, 0, n).error, NavdataError::kTooShort);
  std::vector<std::uint8_t> huge(5000, 0);
  EXPECT_EQ(parseNavdata(huge, n).error, NavdataError::kTooLong);
}

TEST(Navdata, BootstrapPacketMatchesTheRealCapture) {
  // Parrot forum capture: 88 77 66 55 | 10 0C 80 4F | 01 00 00 00 | 00 00 00 00 | FF FF 08 00 | A6 02 00 00
  const std::vector<std::uint8_t> expected = {0x88, 0x77, 0x66, 0x55, 0x10, 0x0C, 0x80, 0x4F,
                                              0x01, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
                                              0xFF, 0xFF, 0x08, 0x00, 0xA6, 0x02, 0x00, 0x00};
  EXPECT_EQ(encodeBootstrapNavdata(0x4F800C10u, 1), expected);
  Navdata n;
  ASSERT_TRUE(parseNavdata(expected, n).ok());
  EXPECT_TRUE(n.bootstrap());
  EXPECT_EQ(n.checksum, 678u);
  EXPECT_FALSE(n.demo.has_value());
  EXPECT_THROW(toAutonomyNavdata(n), std::invalid_argument);
}

TEST(Navdata, WrongOptionSizeIsRejected) {
  Navdata n;
  n.demo.emplace();
  std::vector<std::uint8_t> pkt = encodeNavdata(n);
  pkt[18] = 147;  // demo size field
  // Keep the checksum right so the size check is what fails.
  const std::uint32_t cks = navdataChecksum(pkt.data(), pkt.size() - 8);
  std::memcpy(&pkt[pkt.size() - 4], &cks, 4);
  const auto r = parseNavdata(pkt, n);
  EXPECT_EQ(r.error, NavdataError::kBadOptionSize) << r.message();
  EXPECT_EQ(r.expected, 148u);
  EXPECT_EQ(r.actual, 147u);
}

namespace {
// Builds a packet by hand (not with our encoder): header, then options of the given sizes filled
// with a recognisable byte pattern (byte i of option t is (t * 7 + i) & 0xFF), then the checksum.
struct BuiltOption { std::uint16_t tag, size; };
std::vector<std::uint8_t> buildPacket(const std::vector<BuiltOption>& options) {
  std::vector<std::uint8_t> p(16, 0);
  const std::uint32_t header = 0x55667788u, state = 0x0F800000u, seq = 7, vision = 0;
  std::memcpy(&p[0], &header, 4);
  std::memcpy(&p[4], &state, 4);
  std::memcpy(&p[8], &seq, 4);
  std::memcpy(&p[12], &vision, 4);
  for (const auto& o : options) {
    const std::size_t at = p.size();
    p.resize(at + o.size, 0);
    std::memcpy(&p[at], &o.tag, 2);
    std::memcpy(&p[at + 2], &o.size, 2);
    for (std::size_t i = 4; i < o.size; ++i) p[at + i] = static_cast<std::uint8_t>((o.tag * 7 + i) & 0xFF);
  }
  std::uint32_t cks = 0;
  for (auto b : p) cks += b;
  const std::uint16_t tag = 0xFFFF, size = 8;
  const std::size_t at = p.size();
  p.resize(at + 8);
  std::memcpy(&p[at], &tag, 2);
  std::memcpy(&p[at + 2], &size, 2);
  std::memcpy(&p[at + 4], &cks, 4);
  return p;
}
template <class T>
T fieldAt(const std::vector<std::uint8_t>& pkt, std::size_t offset) {
  T v;
  std::memcpy(&v, &pkt[offset], sizeof v);
  return v;
}
}  // namespace

// Real 2.x firmwares send these sizes (ps-drone recordings, ARDRONE_PROTOCOL.md section 5); the SDK
// copies min(size, struct) and advances by the option's own size. Every combination must parse, the
// first struct bytes must decode to what the packet holds, and the packet must re-encode exactly.
TEST(NavdataOptionSizes, EveryFirmwareSizeParsesDecodesAndReencodes) {
  for (std::uint16_t pwm : {76, 92}) {
    for (std::uint16_t mag : {75, 83}) {
      for (std::uint16_t wind : {56, 64}) {
        for (std::uint16_t zimmu : {12, 216}) {
          const auto pkt = buildPacket({{kTagDemo, 148}, {kTagTime, 8}, {kTagPwm, pwm}, {kTagAltitude, 56},
                                        {kTagPressureRaw, 18}, {kTagMagneto, mag}, {kTagWindSpeed, wind},
                                        {kTagWifi, 8}, {kTagZimmu3000, zimmu}});
          const std::string what = "pwm " + std::to_string(pwm) + " magneto " + std::to_string(mag) + " wind " +
                                   std::to_string(wind) + " zimmu " + std::to_string(zimmu);
          Navdata n;
          const auto r = parseNavdata(pkt, n);
          ASSERT_TRUE(r.ok()) << what << ": " << r.message();
          ASSERT_TRUE(n.demo && n.time && n.pwm && n.altitude && n.pressure_raw && n.magneto && n.wind_speed && n.wifi)
              << what;
          // Offsets of the options in the packet, as built.
          const std::size_t pwm_at = 16 + 148 + 8, alt_at = pwm_at + pwm, pr_at = alt_at + 56, mag_at = pr_at + 18;
          const std::size_t wind_at = mag_at + mag, wifi_at = wind_at + wind, zimmu_at = wifi_at + 8;
          EXPECT_EQ(n.pwm->motor[0], pkt[pwm_at + 4]) << what;
          EXPECT_EQ(n.pwm->altitude_der, fieldAt<float>(pkt, pwm_at + 72)) << what;  // last field of the 76-byte struct
          EXPECT_EQ(n.altitude->altitude_vision, fieldAt<std::int32_t>(pkt, alt_at + 4)) << what;
          EXPECT_EQ(n.magneto->mx, fieldAt<std::int16_t>(pkt, mag_at + 4)) << what;
          EXPECT_EQ(n.magneto->error_var, fieldAt<float>(pkt, mag_at + 71)) << what;
          EXPECT_EQ(n.wind_speed->wind_speed, fieldAt<float>(pkt, wind_at + 4)) << what;
          EXPECT_EQ(n.wind_speed->magneto_debug[2], fieldAt<float>(pkt, wind_at + 52)) << what;
          // wifi comes after the grown options: decoding it right proves the walk used each option's own size.
          EXPECT_EQ(n.wifi->link_quality, fieldAt<std::uint32_t>(pkt, wifi_at + 4)) << what;
          ASSERT_EQ(n.other_options.size(), 1u) << what;
          EXPECT_EQ(n.other_options[0].tag, kTagZimmu3000);
          EXPECT_EQ(n.other_options[0].data.size() + 4, zimmu) << what;
          EXPECT_EQ(n.other_options[0].data[0], pkt[zimmu_at + 4]) << what;
          EXPECT_EQ(n.option_size[kTagPwm], pwm == 76 ? 0 : pwm) << what;
          EXPECT_EQ(n.option_tails.size(), (pwm > 76) + (mag > 75) + (wind > 56)) << what;
          EXPECT_EQ(encodeNavdata(n), pkt) << what << ": parse -> encode not byte-exact";
          EXPECT_NO_THROW(toAutonomyNavdata(n));
        }
      }
    }
  }
}

TEST(NavdataOptionSizes, ShorterThanTheStructDecodesThePrefixAndZeroesTheRest) {
  const auto pkt = buildPacket({{kTagDemo, 148}, {kTagPwm, 12}, {kTagMagneto, 8}, {kTagWifi, 4}});
  Navdata n;
  const auto r = parseNavdata(pkt, n);
  ASSERT_TRUE(r.ok()) << r.message();
  ASSERT_TRUE(n.pwm && n.magneto && n.wifi);
  const std::size_t pwm_at = 16 + 148;
  EXPECT_EQ(n.pwm->motor[3], pkt[pwm_at + 7]);
  EXPECT_EQ(n.pwm->sat_motor[3], pkt[pwm_at + 11]);
  EXPECT_EQ(n.pwm->gaz_feed_forward, 0.f);  // beyond the 12 bytes sent
  EXPECT_EQ(n.magneto->mz, 0);              // magneto sent 4 bytes: mx, my only
  EXPECT_EQ(n.magneto->my, fieldAt<std::int16_t>(pkt, pwm_at + 12 + 6));
  EXPECT_EQ(n.wifi->link_quality, 0u);
  EXPECT_EQ(encodeNavdata(n), pkt);
}

TEST(NavdataOptionSizes, OnlyDemoSizeChecksumAndHeaderReject) {
  for (std::uint16_t demo : {144, 152}) {
    Navdata n;
    const auto r = parseNavdata(buildPacket({{kTagDemo, demo}}), n);
    EXPECT_EQ(r.error, NavdataError::kBadOptionSize) << demo;
    EXPECT_NE(r.message().find("expected 148"), std::string::npos) << r.message();
  }
  // Every other tag 1..27 at a size different from the capture's is accepted.
  for (std::uint16_t tag = 1; tag < kNavdataOptionCount; ++tag) {
    for (int delta : {-3, 8, 100}) {
      const int size = std::max(4, kNavdataOptionSizes[tag] + delta);
      Navdata n;
      const auto pkt = buildPacket({{kTagDemo, 148}, {tag, static_cast<std::uint16_t>(size)}});
      const auto r = parseNavdata(pkt, n);
      EXPECT_TRUE(r.ok()) << "tag " << tag << " size " << size << ": " << r.message();
      EXPECT_EQ(encodeNavdata(n), pkt) << "tag " << tag << " size " << size;
    }
  }
  auto pkt = buildPacket({{kTagDemo, 148}, {kTagPwm, 92}});
  pkt[30] ^= 0x40;
  Navdata n;
  EXPECT_EQ(parseNavdata(pkt, n).error, NavdataError::kBadChecksum);
}

TEST(NavdataOptionSizes, EncoderSendsAFirmwareProfilesSizes) {
  Navdata n;
  n.demo.emplace();
  n.pwm.emplace();
  n.pwm->motor = {1, 2, 3, 4};
  n.magneto.emplace();
  n.magneto->error_var = 2.5f;
  n.option_size[kTagPwm] = 92;
  n.option_size[kTagMagneto] = 83;
  n.other_options.push_back(zeroOption(kTagZimmu3000, 12));
  const auto pkt = encodeNavdata(n);
  EXPECT_EQ(pkt.size(), 16u + 148 + 92 + 83 + 12 + 8);
  EXPECT_EQ(fieldAt<std::uint16_t>(pkt, 16 + 148 + 2), 92);
  EXPECT_EQ(fieldAt<std::uint16_t>(pkt, 16 + 148 + 92 + 2), 83);
  EXPECT_EQ(fieldAt<std::uint16_t>(pkt, 16 + 148 + 92 + 83 + 2), 12);
  Navdata back;
  ASSERT_TRUE(parseNavdata(pkt, back).ok());
  EXPECT_EQ(back.pwm->motor[2], 3);
  EXPECT_EQ(back.magneto->error_var, 2.5f);
  n.option_size[kTagDemo] = 150;
  EXPECT_THROW(encodeNavdata(n), std::invalid_argument);
  EXPECT_THROW(zeroOption(kTagWifi, 3), std::invalid_argument);
}

TEST(Navdata, RandomRoundTripIsExact) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<float> f(-5000.f, 5000.f);
  std::uniform_int_distribution<int> i(-30000, 30000);
  for (int trial = 0; trial < 200; ++trial) {
    Navdata n;
    n.state = rng();
    n.sequence = rng();
    n.vision_defined = rng() & 1;
    if (rng() & 1) {
      n.demo.emplace();
      n.demo->ctrl_state = rng();
      n.demo->theta = f(rng);
      n.demo->psi = f(rng);
      n.demo->altitude = i(rng);
      n.demo->vy = f(rng);
      n.demo->drone_camera_rot[4] = f(rng);
    }
    if (rng() & 1) n.time = NavdataTime{static_cast<std::uint32_t>(rng())};
    if (rng() & 1) {
      n.raw_measures.emplace();
      n.raw_measures->raw_gyros[1] = static_cast<std::int16_t>(i(rng));
      n.raw_measures->gradient = static_cast<std::int16_t>(i(rng));
    }
    if (rng() & 1) { n.phys_measures.emplace(); n.phys_measures->phys_gyros[2] = f(rng); }
    if (rng() & 1) { n.pwm.emplace(); n.pwm->motor[3] = 200; n.pwm->altitude_der = f(rng); }
    if (rng() & 1) { n.altitude.emplace(); n.altitude->est_state = rng(); }
    if (rng() & 1) { n.magneto.emplace(); n.magneto->error_var = f(rng); n.magneto->magneto_calibration_ok = 1; }
    if (rng() & 1) { n.wind_speed.emplace(); n.wind_speed->magneto_debug[2] = f(rng); }
    if (rng() & 1) { n.pressure_raw.emplace(); n.pressure_raw->pressure = i(rng); }
    if (rng() & 1) n.other_options.push_back(zeroOption(kTagZimmu3000));
    const auto bytes = encodeNavdata(n);
    Navdata back;
    const auto r = parseNavdata(bytes, back);
    ASSERT_TRUE(r.ok()) << r.message();
    EXPECT_EQ(back.state, n.state);
    EXPECT_EQ(back.sequence, n.sequence);
    EXPECT_EQ(back.demo.has_value(), n.demo.has_value());
    if (n.demo) {
      EXPECT_EQ(back.demo->theta, n.demo->theta);
      EXPECT_EQ(back.demo->altitude, n.demo->altitude);
      EXPECT_EQ(back.demo->drone_camera_rot[4], n.demo->drone_camera_rot[4]);
    }
    if (n.raw_measures) {
      EXPECT_EQ(back.raw_measures->gradient, n.raw_measures->gradient);
    }
    if (n.magneto) {
      EXPECT_EQ(back.magneto->error_var, n.magneto->error_var);
    }
    if (n.pressure_raw) {
      EXPECT_EQ(back.pressure_raw->pressure, n.pressure_raw->pressure);
    }
    EXPECT_EQ(encodeNavdata(back), bytes);
  }
}

TEST(Navdata, TimeConversion) {
  EXPECT_EQ(NavdataTime::fromSeconds(362.979125), 0x2D4EF0B5u);
  EXPECT_NEAR(NavdataTime{0x2D4EF0B5u}.seconds(), 362.979125, 1e-9);
  EXPECT_THROW(NavdataTime::fromSeconds(std::nan("")), std::invalid_argument);
}

TEST(Navdata, NonFiniteDemoValueIsNamed) {
  Navdata n;
  n.demo.emplace();
  n.demo->vx = std::nanf("");
  try {
    toAutonomyNavdata(n);
    FAIL() << "NaN vx accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("demo.vx"), std::string::npos) << e.what();
  }
}
