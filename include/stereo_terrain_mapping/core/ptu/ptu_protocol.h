// The FLIR PTU-D46 ASCII protocol: commands out, replies in.
//
// A command is a mnemonic with an optional signed integer argument, ended by a delimiter; we end each with
// a space, as the manual allows, so several can go out in one write and the unit answers them in order.
// With echo off (ED) and terse feedback (FT) every command gets one reply line: "*" and an optional value
// when it succeeded, "!" and a message when it did not. Positions and speeds are integers in the unit's
// own "positions"; the resolution query (PR, TR) gives arc-seconds per position.
#pragma once

#include <cstddef>
#include <deque>
#include <optional>
#include <string>

namespace stm {

enum class PtuAxis { kPan, kTilt };

// Command text, delimiter included.
namespace ptu_cmd {
std::string disableEcho();           // ED
std::string terseFeedback();         // FT
std::string immediateMode();         // I: position commands execute at once (not on an Await)
std::string velocityControl();       // CV: the speed command sets a signed velocity
std::string independentControl();    // CI: position control, speed is the slew rate
std::string halt();                  // H: both axes stop
std::string position(PtuAxis axis, long positions);        // PP<n> / TP<n>
std::string speed(PtuAxis axis, long positions_per_s);     // PS<n> / TS<n>
std::string acceleration(PtuAxis axis, long positions_per_s2);  // PA<n> / TA<n>
std::string queryPosition(PtuAxis axis);    // PP / TP
std::string queryResolution(PtuAxis axis);  // PR / TR: arc-seconds per position
std::string queryMinPosition(PtuAxis axis);  // PN / TN
std::string queryMaxPosition(PtuAxis axis);  // PX / TX
std::string queryUpperSpeed(PtuAxis axis);   // PU / TU: the speed limit, positions/s
std::string queryLowerSpeed(PtuAxis axis);   // PL / TL: the lowest non-zero speed the unit accepts, positions/s
std::string queryBothPositions();  // B: pan and tilt in one reply, on units that have it
}  // namespace ptu_cmd

struct PtuReply {
  bool ok = false;    // '*' (true) or '!' (false)
  std::string text;   // what followed the marker, trimmed
};

// Whole values only: "123", "-45", "185.1428"; nothing left over.
std::optional<long> parsePtuInteger(const std::string& text);
std::optional<double> parsePtuNumber(const std::string& text);
// "pan,tilt" or "pan tilt".
bool parsePtuPair(const std::string& text, long* pan, long* tilt);

// Splits a byte stream into replies. A reply starts at a '*' or '!' and ends at CR or LF. Bytes before the
// marker on a line (echoed commands, line noise) are dropped, a line without a marker is dropped whole, and
// a line longer than kMaxLine is discarded up to its end: garbage costs a counted drop, never a wrong reply
// or unbounded memory. A reply cut off by the end of the input waits for the rest.
class PtuReplyParser {
 public:
  static constexpr std::size_t kMaxLine = 160;

  void feed(const char* data, std::size_t size);
  std::optional<PtuReply> next();
  // Forgets a partial line and any replies not yet taken (after a timeout or a resync).
  void clear();
  std::size_t droppedLines() const { return dropped_lines_; }
  std::size_t droppedBytes() const { return dropped_bytes_; }

 private:
  void endLine();

  std::string line_;        // the current reply, from its marker
  bool in_reply_ = false;   // a marker has been seen on this line
  bool overflow_ = false;   // this line is too long: skip to its end
  std::size_t noise_on_line_ = 0;
  std::deque<PtuReply> ready_;
  std::size_t dropped_lines_ = 0;
  std::size_t dropped_bytes_ = 0;
};

}  // namespace stm
