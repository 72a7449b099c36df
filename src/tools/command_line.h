// The command-line tools' argument walk: "--flag value" pairs and bare "--switch"es, in order.
#pragma once

#include <cerrno>
#include <cstdlib>
#include <initializer_list>
#include <stdexcept>
#include <string>

namespace stm {

class CommandLine {
 public:
  CommandLine(int argc, char** argv) : argc_(argc), argv_(argv) {}

  // Advances to the next argument; false at the end.
  bool next() { return ++i_ < argc_ && (flag_ = argv_[i_], true); }
  const std::string& flag() const { return flag_; }
  // The value after the current flag; throws std::invalid_argument when there is none.
  std::string value() {
    if (i_ + 1 >= argc_) throw std::invalid_argument(flag_ + " needs a value");
    return argv_[++i_];
  }
  // The value as a whole number in [lo, hi] (an int's range by default); throws std::invalid_argument
  // naming the flag when it is not one ("--frames: 'ten' is not a whole number"), where std::stoi would
  // say only "stoi", and when it is out of range, where an int would silently wrap.
  long integer(long lo = -2147483647L - 1, long hi = 2147483647L) {
    const std::string v = value();
    char* end = nullptr;
    errno = 0;
    const long n = std::strtol(v.c_str(), &end, 10);
    if (v.empty() || *end != '\0' || errno == ERANGE)
      throw std::invalid_argument(flag_ + ": '" + v + "' is not a whole number");
    if (n < lo || n > hi)
      throw std::invalid_argument(flag_ + ": " + v + " is outside [" + std::to_string(lo) + ", " +
                                  std::to_string(hi) + "]");
    return n;
  }
  // The value as a number (strtod's forms); throws std::invalid_argument naming the flag when it is not one.
  double real() {
    const std::string v = value();
    char* end = nullptr;
    errno = 0;
    const double x = std::strtod(v.c_str(), &end);
    if (v.empty() || *end != '\0' || errno == ERANGE)
      throw std::invalid_argument(flag_ + ": '" + v + "' is not a number");
    return x;
  }
  // The value when it is one of `words`; throws std::invalid_argument naming the flag and the words when it
  // is not ("--sgm-cost must be sad or census, not foo").
  std::string word(std::initializer_list<const char*> words) {
    const std::string v = value();
    std::string list;
    size_t i = 0;
    for (const char* w : words) {
      if (v == w) return v;
      list += (i == 0 ? "" : i + 1 == words.size() ? " or " : ", ") + std::string(w);
      ++i;
    }
    throw std::invalid_argument(flag_ + " must be " + list + ", not " + v);
  }
  [[noreturn]] void unknown() const { throw std::invalid_argument("unknown argument " + flag_); }

 private:
  int argc_;
  char** argv_;
  int i_ = 0;
  std::string flag_;
};

}  // namespace stm
