#include "pf_tracker/core/ardrone/at_command.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

using namespace pf_tracker::ardrone;

// Every worked example of ARDRONE_PROTOCOL.md section 2.
TEST(AtFloat, WorkedExamplesEncodeExactly) {
  EXPECT_EQ(floatToAtInt(-0.8f), -1085485875);
  EXPECT_EQ(floatToAtInt(0.8f), 1061997773);
  EXPECT_EQ(static_cast<std::uint32_t>(floatToAtInt(0.8f)), 0x3F4CCCCDu);
  EXPECT_EQ(static_cast<std::uint32_t>(floatToAtInt(-0.8f)), 0xBF4CCCCDu);
  EXPECT_EQ(floatToAtInt(0.5f), 1056964608);
  EXPECT_EQ(floatToAtInt(-0.5f), -1090519040);
  EXPECT_EQ(floatToAtInt(0.1f), 1036831949);
  EXPECT_EQ(floatToAtInt(-0.1f), -1110651699);
  EXPECT_EQ(floatToAtInt(0.75f), 1061158912);
  EXPECT_EQ(floatToAtInt(1.0f), 1065353216);
  EXPECT_EQ(floatToAtInt(-1.0f), -1082130432);
  EXPECT_EQ(floatToAtInt(0.0f), 0);
  EXPECT_EQ(atIntToFloat(-1085485875), -0.8f);
}

TEST(AtEncoder, PyardroneDocExample) {
  AtEncoder enc(10);
  EXPECT_EQ(enc.pcmd(1, 0.f, 0.8f, 0.f, 0.f), "AT*PCMD=10,1,0,1061997773,0,0\r");
  EXPECT_EQ(enc.nextSequence(), 11u);
}

TEST(AtEncoder, RefValuesAndSequence) {
  AtEncoder enc;
  EXPECT_EQ(enc.ref(false, false), "AT*REF=1,290717696\r");
  EXPECT_EQ(enc.ref(true, false), "AT*REF=2,290718208\r");
  EXPECT_EQ(enc.ref(false, true), "AT*REF=3,290717952\r");
  enc.resetSequence();
  EXPECT_EQ(enc.refRaw(512), "AT*REF=1,512\r");
}

TEST(AtEncoder, EveryCommand) {
  AtEncoder enc(5);
  EXPECT_EQ(enc.pcmdMag(1, -0.5f, 0.f, 0.1f, 1.f, 0.f, 0.f),
            "AT*PCMD_MAG=5,1,-1090519040,0,1036831949,1065353216,0,0\r");
  EXPECT_EQ(enc.ftrim(), "AT*FTRIM=6\r");
  EXPECT_EQ(enc.calib(0), "AT*CALIB=7,0\r");
  EXPECT_EQ(enc.config("control:euler_angle_max", "0.25"),
            "AT*CONFIG=8,\"control:euler_angle_max\",\"0.25\"\r");
  EXPECT_EQ(enc.configIds("a", "b", "c"), "AT*CONFIG_IDS=9,\"a\",\"b\",\"c\"\r");
  EXPECT_EQ(enc.comwdg(), "AT*COMWDG=10\r");
  EXPECT_EQ(enc.ctrl(5), "AT*CTRL=11,5,0\r");
  EXPECT_EQ(enc.led(3, 0.5f, 2), "AT*LED=12,3,1056964608,2\r");
  EXPECT_EQ(enc.anim(16, 1000), "AT*ANIM=13,16,1000\r");
}

TEST(AtEncoder, RejectsBadArgumentsNamingThem) {
  AtEncoder enc;
  try {
    enc.pcmd(1, std::nanf(""), 0.f, 0.f, 0.f);
    FAIL() << "NaN roll accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("roll"), std::string::npos) << e.what();
  }
  EXPECT_THROW(enc.pcmd(1, 0.f, 1.5f, 0.f, 0.f), std::invalid_argument);
  EXPECT_THROW(enc.config("a\"b", "x"), std::invalid_argument);
  EXPECT_THROW(enc.config("a", "x\r"), std::invalid_argument);
  EXPECT_THROW(enc.anim(20, 0), std::invalid_argument);
  EXPECT_THROW(enc.led(21, 1.f, 1), std::invalid_argument);
  EXPECT_THROW(enc.led(1, 0.f, 1), std::invalid_argument);
  EXPECT_EQ(enc.nextSequence(), 1u) << "a rejected command must not consume a sequence number";
}

TEST(AtPack, NeverExceedsLimitNorSplits) {
  AtEncoder enc;
  std::vector<std::string> cmds;
  for (int i = 0; i < 200; ++i) cmds.push_back(i % 3 ? enc.pcmd(1, 0.1f, -0.2f, 0.3f, -0.4f)
                                                     : enc.config("general:key" + std::to_string(i), "v"));
  const auto packets = packAtCommands(cmds);
  ASSERT_GT(packets.size(), 1u);
  std::string joined, all;
  for (const auto& p : packets) {
    EXPECT_LE(p.size(), kMaxAtDatagramChars);
    EXPECT_EQ(p.substr(0, 3), "AT*");
    EXPECT_EQ(p.back(), '\r');
    joined += p;
  }
  for (const auto& c : cmds) all += c;
  EXPECT_EQ(joined, all);
  EXPECT_THROW(packAtCommands({std::string(1025, 'A')}), std::invalid_argument);
}

TEST(AtDecoder, DecodesWhatTheEncoderWrites) {
  AtEncoder enc;
  // Appended one by one: the evaluation order of a chain of + is unspecified.
  std::string dgram = enc.ref(true, false);
  dgram += enc.pcmd(1, -0.8f, 0.5f, 0.f, 1.f);
  dgram += enc.config("general:navdata_demo", "TRUE");
  dgram += enc.ctrl(5);
  dgram += enc.comwdg();
  dgram += enc.pcmdMag(1, 0.f, 0.f, 0.f, 0.f, 0.f, 0.f);
  dgram += enc.led(1, 2.f, 3);
  dgram += enc.anim(2, 0);
  dgram += enc.ftrim();
  dgram += enc.calib(0);
  dgram += enc.configIds("s", "u", "a");
  AtDecoder dec;
  const auto cmds = dec.decode(dgram);
  ASSERT_EQ(cmds.size(), 11u) << dgram << " rejected " << dec.stats().totalRejected() << " bad arg "
                             << dec.stats().rejected[static_cast<int>(AtReject::kBadArgument)] << " count "
                             << dec.stats().rejected[static_cast<int>(AtReject::kWrongArgumentCount)];
  EXPECT_EQ(cmds[0].type, AtType::kRef);
  EXPECT_EQ(static_cast<std::uint32_t>(cmds[0].ints[0]), 290718208u);
  EXPECT_EQ(cmds[1].type, AtType::kPcmd);
  EXPECT_EQ(cmds[1].sequence, 2u);
  EXPECT_EQ(atIntToFloat(cmds[1].ints[1]), -0.8f);
  EXPECT_EQ(atIntToFloat(cmds[1].ints[2]), 0.5f);
  EXPECT_EQ(cmds[2].type, AtType::kConfig);
  EXPECT_EQ(cmds[2].strings[0], "general:navdata_demo");
  EXPECT_EQ(cmds[2].strings[1], "TRUE");
  EXPECT_EQ(cmds[3].type, AtType::kCtrl);
  EXPECT_EQ(cmds[3].ints[0], 5);
  EXPECT_EQ(cmds[4].type, AtType::kComwdg);
  EXPECT_EQ(cmds[5].type, AtType::kPcmdMag);
  EXPECT_EQ(cmds[10].type, AtType::kConfigIds);
  EXPECT_EQ(dec.stats().accepted, 11u);
  EXPECT_EQ(dec.stats().totalRejected(), 0u);
}

TEST(AtDecoder, SplitsOnCrLfAndCrlfAndAcceptsBareRef) {
  AtDecoder dec;
  const auto cmds = dec.decode("AT*REF=1,512\nAT*REF=2,0\r\nAT*REF=3,256\rAT*PCMD=4,0,0,0,0,0");
  ASSERT_EQ(cmds.size(), 4u);
  EXPECT_EQ(cmds[0].ints[0], 512);
  EXPECT_EQ(cmds[1].ints[0], 0);
  EXPECT_EQ(cmds[2].ints[0], 256);
  EXPECT_EQ(cmds[3].type, AtType::kPcmd);
}

TEST(AtDecoder, SequenceRule) {
  AtDecoder dec;
  EXPECT_EQ(dec.decode("AT*REF=100,0\r").size(), 1u);
  EXPECT_EQ(dec.decode("AT*REF=100,0\r").size(), 0u);   // not greater
  EXPECT_EQ(dec.decode("AT*REF=50,0\r").size(), 0u);    // older
  EXPECT_EQ(dec.decode("AT*REF=1,0\r").size(), 1u);     // 1 resets
  EXPECT_EQ(dec.decode("AT*REF=2,0\r").size(), 1u);
  EXPECT_EQ(dec.stats().rejected[static_cast<int>(AtReject::kStaleSequence)], 2u);
  // node-ar-drone starts at 0: after a reset the first packet's REF 0 is accepted, then PCMD 1.
  AtDecoder fresh;
  EXPECT_EQ(fresh.decode("AT*REF=0,0\rAT*PCMD=1,0,0,0,0,0\r").size(), 2u);
}

TEST(AtDecoder, RejectsMalformedWithCountedReasons) {
  AtDecoder dec;
  const char* bad[] = {"HELLO", "AT*REF", "AT*=1,2", "AT*REF=x,1", "AT*REF=,1", "AT*REF=2,abc",
                       "AT*PCMD=3,1,2", "AT*CONFIG=4,\"a\"", "AT*CONFIG=5,\"a,\"b\"", "AT*REF=6,1,2",
                       "AT*ref=7,0", "AT*CONFIG=8,\"unterminated", "AT*REF=99999999999,0",
                       "AT*REF=9,99999999999"};
  for (const char* b : bad) EXPECT_TRUE(dec.decode(b).empty()) << b;
  const auto& st = dec.stats();
  EXPECT_EQ(st.accepted, 0u);
  EXPECT_EQ(st.totalRejected(), sizeof(bad) / sizeof(bad[0]));
  EXPECT_GE(st.rejected[static_cast<int>(AtReject::kNotAtCommand)], 3u);
  EXPECT_GE(st.rejected[static_cast<int>(AtReject::kBadSequence)], 2u);
  EXPECT_GE(st.rejected[static_cast<int>(AtReject::kBadArgument)], 2u);
  EXPECT_GE(st.rejected[static_cast<int>(AtReject::kWrongArgumentCount)], 3u);
  // A datagram over 1024 characters is dropped entirely, even if it begins with a good command.
  std::string big = "AT*REF=1,0\r" + std::string(1100, 'x');
  EXPECT_TRUE(dec.decode(big).empty());
  EXPECT_EQ(st.rejected[static_cast<int>(AtReject::kDatagramTooLong)], 1u);
}

TEST(AtDecoder, UnknownCommandsAreIgnoredButCounted) {
  AtDecoder dec;
  const auto cmds = dec.decode("AT*PMODE=1,2\rAT*MISC=2,2,20,2000,3000\r");
  ASSERT_EQ(cmds.size(), 2u);
  EXPECT_EQ(cmds[0].type, AtType::kOther);
  EXPECT_EQ(dec.stats().unknown_ignored, 2u);
}

TEST(AtDecoder, CommaInsideQuotesIsKept) {
  AtDecoder dec;
  const auto cmds = dec.decode("AT*CONFIG=1,\"control:flight_anim\",\"3,1000\"\r");
  ASSERT_EQ(cmds.size(), 1u);
  EXPECT_EQ(cmds[0].strings[1], "3,1000");
}
