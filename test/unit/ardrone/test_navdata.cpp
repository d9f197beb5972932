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
