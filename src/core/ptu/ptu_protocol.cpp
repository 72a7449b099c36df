#include "stereo_terrain_mapping/core/ptu/ptu_protocol.h"

#include <cerrno>
#include <cstdlib>

namespace stm {
namespace ptu_cmd {
namespace {
char axisLetter(PtuAxis axis) { return axis == PtuAxis::kPan ? 'P' : 'T'; }
std::string withArg(PtuAxis axis, char op, long value) {
  return std::string(1, axisLetter(axis)) + op + std::to_string(value) + ' ';
}
std::string query(PtuAxis axis, char op) { return std::string(1, axisLetter(axis)) + op + ' '; }
}  // namespace

std::string disableEcho() { return "ED "; }
std::string terseFeedback() { return "FT "; }
std::string immediateMode() { return "I "; }
std::string velocityControl() { return "CV "; }
std::string independentControl() { return "CI "; }
std::string halt() { return "H "; }
std::string position(PtuAxis axis, long positions) { return withArg(axis, 'P', positions); }
std::string speed(PtuAxis axis, long positions_per_s) { return withArg(axis, 'S', positions_per_s); }
std::string acceleration(PtuAxis axis, long positions_per_s2) { return withArg(axis, 'A', positions_per_s2); }
std::string queryPosition(PtuAxis axis) { return query(axis, 'P'); }
std::string queryResolution(PtuAxis axis) { return query(axis, 'R'); }
std::string queryMinPosition(PtuAxis axis) { return query(axis, 'N'); }
std::string queryMaxPosition(PtuAxis axis) { return query(axis, 'X'); }
std::string queryUpperSpeed(PtuAxis axis) { return query(axis, 'U'); }
std::string queryLowerSpeed(PtuAxis axis) { return query(axis, 'L'); }
std::string queryBothPositions() { return "B "; }
}  // namespace ptu_cmd

std::optional<long> parsePtuInteger(const std::string& text) {
  if (text.empty()) return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (errno != 0 || end == text.c_str() || *end != '\0') return std::nullopt;
  return v;
}

std::optional<double> parsePtuNumber(const std::string& text) {
  if (text.empty()) return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (errno != 0 || end == text.c_str() || *end != '\0') return std::nullopt;
  return v;
}

bool parsePtuPair(const std::string& text, long* pan, long* tilt) {
  const std::size_t sep = text.find_first_of(", ");
  if (sep == std::string::npos) return false;
  std::size_t second = text.find_first_not_of(", ", sep);
  if (second == std::string::npos) return false;
  const auto a = parsePtuInteger(text.substr(0, sep));
  const auto b = parsePtuInteger(text.substr(second));
  if (!a || !b) return false;
  *pan = *a;
  *tilt = *b;
  return true;
}

void PtuReplyParser::feed(const char* data, std::size_t size) {
  for (std::size_t i = 0; i < size; ++i) {
    const char c = data[i];
    if (c == '\r' || c == '\n') {
      endLine();
      continue;
    }
    if (overflow_) {
      ++dropped_bytes_;
      continue;
    }
    if (!in_reply_) {
      if (c == '*' || c == '!') {
        in_reply_ = true;
        line_.assign(1, c);
      } else {
        ++noise_on_line_;
      }
      continue;
    }
    if (line_.size() >= kMaxLine) {
      overflow_ = true;
      dropped_bytes_ += line_.size() + 1;
      line_.clear();
      continue;
    }
    line_.push_back(c);
  }
}

void PtuReplyParser::endLine() {
  dropped_bytes_ += noise_on_line_;
  if (overflow_) {
    ++dropped_lines_;
  } else if (in_reply_) {
    PtuReply reply;
    reply.ok = line_[0] == '*';
    const std::size_t b = line_.find_first_not_of(" \t", 1);
    const std::size_t e = line_.find_last_not_of(" \t");
    if (b != std::string::npos && e >= b) reply.text = line_.substr(b, e - b + 1);
    ready_.push_back(std::move(reply));
  } else if (noise_on_line_ > 0) {
    ++dropped_lines_;
  }
  line_.clear();
  in_reply_ = false;
  overflow_ = false;
  noise_on_line_ = 0;
}

std::optional<PtuReply> PtuReplyParser::next() {
  if (ready_.empty()) return std::nullopt;
  PtuReply r = std::move(ready_.front());
  ready_.pop_front();
  return r;
}

void PtuReplyParser::clear() {
  line_.clear();
  in_reply_ = overflow_ = false;
  noise_on_line_ = 0;
  ready_.clear();
}

}  // namespace stm
