// The command-line tools' argument walk: "--flag value" pairs and bare "--switch"es, in order.
#pragma once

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
  [[noreturn]] void unknown() const { throw std::invalid_argument("unknown argument " + flag_); }

 private:
  int argc_;
  char** argv_;
  int i_ = 0;
  std::string flag_;
};

}  // namespace stm
