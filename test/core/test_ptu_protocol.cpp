// The PTU-D46 protocol in memory: command text, the simulated unit's answers, and the reply parser under
// garbage, truncation and interleaved noise (fuzzed with fixed seeds). No serial line, no roscore.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "stereo_terrain_mapping/core/ptu/ptu_limits.h"
#include "stereo_terrain_mapping/core/ptu/ptu_protocol.h"
#include "stereo_terrain_mapping/core/ptu/ptu_simulator.h"

namespace stm {
namespace {

std::vector<PtuReply> parseAll(const std::string& bytes) {
  PtuReplyParser p;
  p.feed(bytes.data(), bytes.size());
  std::vector<PtuReply> out;
  while (auto r = p.next()) out.push_back(*r);
  return out;
}

// Sends commands to the unit the way the driver does (echo off, terse first) and parses what comes back.
std::vector<PtuReply> roundTrip(PtuSimulator* unit, const std::string& commands, double t) {
  return parseAll(unit->receive(commands, t));
}

TEST(PtuProtocol, CommandText) {
  EXPECT_EQ(ptu_cmd::position(PtuAxis::kPan, -1234), "PP-1234 ");
  EXPECT_EQ(ptu_cmd::speed(PtuAxis::kTilt, 500), "TS500 ");
  EXPECT_EQ(ptu_cmd::queryResolution(PtuAxis::kTilt), "TR ");
  EXPECT_EQ(ptu_cmd::queryBothPositions(), "B ");
}

TEST(PtuProtocol, RoundTripsAgainstTheSimulatedUnit) {
  PtuSimulator unit;
  // Powered up verbose with echo: the echoed command precedes each marker and the parser drops it.
  auto r = roundTrip(&unit, "ED FT PR ", 0.0);
  ASSERT_EQ(r.size(), 3u);
  EXPECT_TRUE(r[0].ok && r[1].ok && r[2].ok);
  EXPECT_NEAR(*parsePtuNumber(r[2].text), 185.1428, 1e-4);

  const PtuLimits lim = paperPtuLimits();
  r = roundTrip(&unit, "PN PX TN TX PU TU ", 0.0);
  ASSERT_EQ(r.size(), 6u);
  EXPECT_EQ(*parsePtuInteger(r[0].text), lim.pan.min_position);
  EXPECT_EQ(*parsePtuInteger(r[1].text), lim.pan.max_position);
  EXPECT_EQ(*parsePtuInteger(r[2].text), lim.tilt.min_position);
  EXPECT_EQ(*parsePtuInteger(r[3].text), lim.tilt.max_position);
  EXPECT_EQ(*parsePtuInteger(r[4].text), lim.pan.max_speed);

  // A position command, executed immediately, then read back once the unit has had time to get there.
  r = roundTrip(&unit, ptu_cmd::speed(PtuAxis::kPan, 2000) + ptu_cmd::position(PtuAxis::kPan, 600) +
                           ptu_cmd::position(PtuAxis::kTilt, -300), 0.0);
  ASSERT_EQ(r.size(), 3u);
  for (const auto& x : r) EXPECT_TRUE(x.ok) << x.text;
  r = roundTrip(&unit, "B PP TP ", 2.0);
  ASSERT_EQ(r.size(), 3u);
  long pan = 0, tilt = 0;
  ASSERT_TRUE(parsePtuPair(r[0].text, &pan, &tilt));
  EXPECT_EQ(pan, 600);
  EXPECT_EQ(tilt, -300);
  EXPECT_EQ(*parsePtuInteger(r[1].text), 600);
  EXPECT_EQ(*parsePtuInteger(r[2].text), -300);

  // Out of range and malformed arguments are refused with a message, and nothing moves.
  r = roundTrip(&unit, ptu_cmd::position(PtuAxis::kPan, lim.pan.max_position + 1) + "PPabc XYZ ", 2.0);
  ASSERT_EQ(r.size(), 3u);
  EXPECT_FALSE(r[0].ok);
  EXPECT_NE(r[0].text.find("Maximum allowable Pan position"), std::string::npos);
  EXPECT_FALSE(r[1].ok);
  EXPECT_FALSE(r[2].ok);
  r = roundTrip(&unit, "PP ", 4.0);
  EXPECT_EQ(*parsePtuInteger(r.at(0).text), 600);
}

TEST(PtuProtocol, SimulatedUnitKeepsItsSpeedAndAccelerationLimits) {
  PtuSimulatorConfig c;
  PtuSimulator unit(c);
  unit.execute("CV", 0.0);
  unit.execute("PS" + std::to_string(c.limits.pan.max_speed), 0.0);
  // Velocity ramps at the acceleration limit...
  unit.advanceTo(0.1);
  EXPECT_NEAR(unit.velocity(true), c.acceleration * 0.1, 0.02 * c.acceleration * 0.1);
  // ...and saturates at the speed limit; a faster request is refused.
  unit.advanceTo(1.0);
  EXPECT_NEAR(unit.velocity(true), c.limits.pan.max_speed, 1.0);
  EXPECT_FALSE(parseAll(unit.execute("PS" + std::to_string(c.limits.pan.max_speed + 1), 1.0)).at(0).ok);
  // It stops at its range limit.
  unit.advanceTo(5.0);
  EXPECT_EQ(unit.position(true), c.limits.pan.max_position);
  EXPECT_EQ(unit.velocity(true), 0.0);
}

TEST(PtuProtocol, ParserSurvivesTruncationAtEveryByte) {
  const std::string stream = "* 12\r\n! Illegal argument\r\n*\r\n* -34,56\r\n";
  const auto whole = parseAll(stream);
  ASSERT_EQ(whole.size(), 4u);
  EXPECT_EQ(whole[0].text, "12");
  EXPECT_FALSE(whole[1].ok);
  EXPECT_EQ(whole[1].text, "Illegal argument");
  EXPECT_TRUE(whole[2].ok && whole[2].text.empty());
  for (std::size_t cut = 0; cut <= stream.size(); ++cut) {
    PtuReplyParser p;
    std::vector<std::string> texts;
    p.feed(stream.data(), cut);
    while (auto r = p.next()) texts.push_back(r->text);
    p.feed(stream.data() + cut, stream.size() - cut);
    while (auto r = p.next()) texts.push_back(r->text);
    ASSERT_EQ(texts.size(), 4u) << "cut at " << cut;
    EXPECT_EQ(texts[0], "12") << "cut at " << cut;
    EXPECT_EQ(texts[3], "-34,56") << "cut at " << cut;
  }
}

TEST(PtuProtocol, ParserDropsGarbageAndOverlongLines) {
  const std::string junk(400, 'x');
  const auto r = parseAll("noise without marker\r\nPP * 77\r\n" + junk + "\r\n*" + junk + "\n* 5\n");
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].text, "77");  // the echo before the marker is not part of the reply
  EXPECT_EQ(r[1].text, "5");   // the over-long reply is discarded, the next one is whole
  PtuReplyParser p;
  p.feed(junk.data(), junk.size());
  EXPECT_FALSE(p.next());
  p.clear();
  p.feed("* 9\n", 4);
  EXPECT_EQ(p.next()->text, "9");
}

// Valid replies separated by random noise lines (no markers, no line ends inside) come through unchanged and
// in order; random bytes of any kind never produce more replies than line ends, nor a reply longer than the cap.
TEST(PtuProtocol, ParserFuzz) {
  std::mt19937 rng(12345);
  for (int trial = 0; trial < 200; ++trial) {
    std::string stream;
    std::vector<long> sent;
    for (int i = 0; i < 20; ++i) {
      const int noise = rng() % 30;
      for (int k = 0; k < noise; ++k) {
        char c = static_cast<char>(32 + rng() % 95);
        if (c == '*' || c == '!') c = '#';
        stream.push_back(c);
      }
      if (noise > 0 && rng() % 2) stream += "\r\n";
      const long v = static_cast<long>(rng() % 20001) - 10000;
      sent.push_back(v);
      stream += "* " + std::to_string(v) + "\r\n";
    }
    PtuReplyParser p;
    std::size_t pos = 0;
    std::vector<long> got;
    while (pos < stream.size()) {  // fed in random pieces
      const std::size_t n = std::min<std::size_t>(stream.size() - pos, 1 + rng() % 17);
      p.feed(stream.data() + pos, n);
      pos += n;
      while (auto r = p.next()) {
        ASSERT_TRUE(r->ok);
        auto v = parsePtuInteger(r->text);
        ASSERT_TRUE(v.has_value()) << r->text;
        got.push_back(*v);
      }
    }
    ASSERT_EQ(got, sent) << "trial " << trial;
  }
  for (int trial = 0; trial < 200; ++trial) {
    std::string bytes(2000, '\0');
    for (char& c : bytes) c = static_cast<char>(rng() % 256);
    const std::size_t line_ends = std::count(bytes.begin(), bytes.end(), '\n') + std::count(bytes.begin(), bytes.end(), '\r');
    PtuReplyParser p;
    p.feed(bytes.data(), bytes.size());
    std::size_t n = 0;
    while (auto r = p.next()) {
      ++n;
      EXPECT_LE(r->text.size(), PtuReplyParser::kMaxLine);
    }
    EXPECT_LE(n, line_ends);
  }
}

TEST(PtuProtocol, NumbersParseStrictly) {
  EXPECT_EQ(*parsePtuInteger("-907"), -907);
  EXPECT_FALSE(parsePtuInteger("12x"));
  EXPECT_FALSE(parsePtuInteger(""));
  EXPECT_FALSE(parsePtuInteger("99999999999999999999999"));
  long a, b;
  EXPECT_FALSE(parsePtuPair("12", &a, &b));
  EXPECT_FALSE(parsePtuPair("12,", &a, &b));
  EXPECT_TRUE(parsePtuPair("12 -3", &a, &b));
  EXPECT_EQ(b, -3);
}

TEST(PtuLimits, PaperUnitAndClamping) {
  const PtuLimits l = paperPtuLimits();
  const double deg = M_PI / 180.0;
  EXPECT_NEAR(l.pan.maxRad(), 159.0 * deg, l.pan.radPerPosition());
  EXPECT_NEAR(l.tilt.minRad(), -47.0 * deg, l.tilt.radPerPosition());
  EXPECT_NEAR(l.tilt.maxRad(), 31.0 * deg, l.tilt.radPerPosition());
  EXPECT_NEAR(l.pan.maxSpeedRad(), 145.0 * deg, l.pan.radPerPosition());
  for (double rad : {-10.0, 10.0, double(NAN), double(INFINITY), -double(INFINITY), 0.3}) {
    const long p = l.tilt.clampedPosition(rad);
    EXPECT_GE(p, l.tilt.min_position);
    EXPECT_LE(p, l.tilt.max_position);
    const long s = l.pan.clampedSpeed(rad * 100.0);
    EXPECT_LE(std::abs(s), l.pan.max_speed);
  }
  EXPECT_EQ(l.tilt.clampedPosition(-10.0), l.tilt.min_position);
  EXPECT_EQ(l.pan.clampedSpeed(NAN), 0);
}

}  // namespace
}  // namespace stm
