// bench_ardrone_codec: navdata parses per second and AT commands encoded / decoded per second, each
// with a baseline measured in the same run (memcpy of the packet; ostringstream encoder; sscanf
// decoder), printed as ratios. Run by `make bench`.
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "pf_tracker/core/ardrone/at_command.hpp"
#include "pf_tracker/core/ardrone/navdata.hpp"

using namespace pf_tracker::ardrone;
using Clock = std::chrono::steady_clock;

namespace {

std::uint64_t g_sink = 0;  // printed at the end so the compiler keeps the work

template <class F>
double perSecond(long n, F&& f) {
  f(n / 20);  // warm-up
  const auto t0 = Clock::now();
  f(n);
  return n / std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string naiveEncode(std::uint32_t seq, bool takeoff, float roll, float pitch) {
  // The straightforward way: iostreams and a union-free bit copy per float.
  std::ostringstream o;
  auto bits = [](float f) { std::int32_t i; std::memcpy(&i, &f, 4); return i; };
  o << "AT*REF=" << seq << "," << (290717696 | (takeoff ? 512 : 0)) << "\r";
  o << "AT*PCMD=" << seq + 1 << ",1," << bits(roll) << "," << bits(pitch) << ",0,0\r";
  return o.str();
}

int naiveDecode(const std::string& dgram) {
  // sscanf per line, as a quick emulator would do it.
  int n = 0;
  std::size_t start = 0;
  while (start < dgram.size()) {
    std::size_t end = dgram.find('\r', start);
    if (end == std::string::npos) end = dgram.size();
    const std::string line = dgram.substr(start, end - start);
    unsigned seq;
    int a, b, c, d, e;
    if (std::sscanf(line.c_str(), "AT*PCMD=%u,%d,%d,%d,%d,%d", &seq, &a, &b, &c, &d, &e) == 6) ++n;
    else if (std::sscanf(line.c_str(), "AT*REF=%u,%d", &seq, &a) == 2) ++n;
    start = end + 1;
  }
  return n;
}

}  // namespace

int main() {
  std::vector<std::uint8_t> packet;
  const char* fixture = PF_SOURCE_DIR "/../shared/data/navdata.bin";
  std::ifstream f(fixture, std::ios::binary);
  if (f) {
    packet.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
    std::printf("navdata packet: real capture %s (%zu bytes, options 0..27)\n", fixture, packet.size());
  } else {
    Navdata n;
    n.demo.emplace();
    n.time.emplace();
    n.raw_measures.emplace();
    n.phys_measures.emplace();
    for (std::uint16_t t = 4; t < kNavdataOptionCount; ++t) n.other_options.push_back(zeroOption(t));
    packet = encodeNavdata(n);
    std::printf("navdata packet: %s absent, using a synthetic full packet (%zu bytes)\n", fixture, packet.size());
  }

  // ---- navdata ----
  Navdata out;
  const double parse_rate = perSecond(200000, [&](long n) {
    for (long i = 0; i < n; ++i) {
      const auto r = parseNavdata(packet, out);
      g_sink += r.ok() ? out.sequence : 1;
    }
  });
  std::vector<std::uint8_t> copy(packet.size());
  const double memcpy_rate = perSecond(2000000, [&](long n) {
    for (long i = 0; i < n; ++i) {
      packet[i % 16] ^= 1;  // defeat hoisting
      std::memcpy(copy.data(), packet.data(), packet.size());
      g_sink += copy[i % copy.size()];
    }
  });
  const double checksum_rate = perSecond(500000, [&](long n) {
    for (long i = 0; i < n; ++i) g_sink += navdataChecksum(packet.data(), packet.size() - 8);
  });
  std::vector<std::uint8_t> encoded;
  Navdata parsed;
  parseNavdata(packet, parsed);
  const double encode_rate = perSecond(200000, [&](long n) {
    for (long i = 0; i < n; ++i) {
      parsed.sequence = static_cast<std::uint32_t>(i);
      encodeNavdata(parsed, encoded);
      g_sink += encoded[8];
    }
  });
  std::printf("navdata parse (full validation, all options): %12.0f packets/s  (%.2f us each)\n", parse_rate, 1e6 / parse_rate);
  std::printf("navdata encode (emulator side):               %12.0f packets/s\n", encode_rate);
  std::printf("baseline memcpy of the packet:                %12.0f copies/s  -> parse costs %.1f memcpys\n",
              memcpy_rate, memcpy_rate / parse_rate);
  std::printf("baseline byte-sum checksum alone:             %12.0f sums/s    -> parse costs %.2f checksums\n",
              checksum_rate, checksum_rate / parse_rate);
  std::printf("headroom at 200 Hz navdata: one core parses %.0fx the full-mode stream\n", parse_rate / 200.0);

  // ---- AT encode ----
  AtEncoder enc;
  const double enc_rate = perSecond(1000000, [&](long n) {
    for (long i = 0; i < n; ++i) {
      const std::string a = enc.ref(true, false);
      const std::string b = enc.pcmd(1, 0.1f, -0.2f, 0.f, 0.f);
      g_sink += a.size() + b.size();
    }
  }) * 2.0;
  std::uint32_t seq = 1;
  const double naive_rate = perSecond(300000, [&](long n) {
    for (long i = 0; i < n; ++i) {
      g_sink += naiveEncode(seq, true, 0.1f, -0.2f).size();
      seq += 2;
    }
  }) * 2.0;
  {
    AtEncoder check(7);
    std::string ours = check.ref(true, false);
    ours += check.pcmd(1, 0.1f, -0.2f, 0.f, 0.f);
    if (ours != naiveEncode(7, true, 0.1f, -0.2f)) {
      std::fprintf(stderr, "baseline encoder disagrees with ours: '%s'\n", naiveEncode(7, true, 0.1f, -0.2f).c_str());
      return 1;
    }
  }
  std::printf("AT encode (to_chars):                         %12.0f commands/s\n", enc_rate);
  std::printf("baseline ostringstream encoder:               %12.0f commands/s -> ratio %.1fx\n", naive_rate,
              enc_rate / naive_rate);

  // ---- AT decode ----
  AtEncoder e2;
  std::string dgram = e2.ref(true, false);
  dgram += e2.pcmd(1, 0.1f, -0.2f, 0.3f, 0.f);
  AtDecoder dec;
  std::vector<AtCommand> cmds;
  const double dec_rate = perSecond(300000, [&](long n) {
    for (long i = 0; i < n; ++i) {
      cmds.clear();
      dec.resetSequence();
      dec.decode(dgram, cmds);
      g_sink += cmds.size();
    }
  }) * 2.0;
  const double sscanf_rate = perSecond(300000, [&](long n) {
    for (long i = 0; i < n; ++i) g_sink += static_cast<std::uint64_t>(naiveDecode(dgram));
  }) * 2.0;
  std::printf("AT decode (validated, sequence rule):         %12.0f commands/s\n", dec_rate);
  std::printf("baseline sscanf decoder (no validation):      %12.0f commands/s -> ratio %.1fx\n", sscanf_rate,
              dec_rate / sscanf_rate);
  std::printf("(sink %llu)\n", static_cast<unsigned long long>(g_sink % 1000));
  return 0;
}
