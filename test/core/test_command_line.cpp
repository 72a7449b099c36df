// The tools' argument walk (src/tools/command_line.h): numbers parsed whole, and every bad value named by
// its flag, so that a typo in a long command says which argument it was.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "command_line.h"

namespace stm {
namespace {

// The message of the exception that the first flag's value parsing throws, or "" when it parses.
template <typename Parse>
std::string errorOf(std::vector<std::string> words, Parse parse) {
  words.insert(words.begin(), "tool");
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(&w[0]);
  CommandLine cl(static_cast<int>(argv.size()), argv.data());
  EXPECT_TRUE(cl.next());
  try {
    parse(cl);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(CommandLine, NumbersParseWholeAndErrorsNameTheFlag) {
  long n = 0;
  double x = 0.0;
  EXPECT_EQ(errorOf({"--frames", "40"}, [&](CommandLine& cl) { n = cl.integer(); }), "");
  EXPECT_EQ(n, 40);
  EXPECT_EQ(errorOf({"--offset", "-7"}, [&](CommandLine& cl) { n = cl.integer(); }), "");
  EXPECT_EQ(n, -7);
  EXPECT_EQ(errorOf({"--rate", "2.5e-1"}, [&](CommandLine& cl) { x = cl.real(); }), "");
  EXPECT_DOUBLE_EQ(x, 0.25);
  // What std::stoi accepted as 12, or reported as "stoi".
  EXPECT_EQ(errorOf({"--frames", "12abc"}, [](CommandLine& cl) { cl.integer(); }),
            "--frames: '12abc' is not a whole number");
  EXPECT_EQ(errorOf({"--frames", "ten"}, [](CommandLine& cl) { cl.integer(); }),
            "--frames: 'ten' is not a whole number");
  EXPECT_EQ(errorOf({"--frames", ""}, [](CommandLine& cl) { cl.integer(); }), "--frames: '' is not a whole number");
  EXPECT_EQ(errorOf({"--rate", "fast"}, [](CommandLine& cl) { cl.real(); }), "--rate: 'fast' is not a number");
  EXPECT_EQ(errorOf({"--rate", "1.0x"}, [](CommandLine& cl) { cl.real(); }), "--rate: '1.0x' is not a number");
  // Out of an int's range (which an int would wrap), or of the caller's.
  EXPECT_EQ(errorOf({"--baud", "99999999999"}, [](CommandLine& cl) { cl.integer(); }),
            "--baud: 99999999999 is outside [-2147483648, 2147483647]");
  EXPECT_EQ(errorOf({"--seed", "-1"}, [](CommandLine& cl) { cl.integer(0, 4294967295L); }),
            "--seed: -1 is outside [0, 4294967295]");
  EXPECT_EQ(errorOf({"--seed", "4294967295"}, [&](CommandLine& cl) { n = cl.integer(0, 4294967295L); }), "");
  EXPECT_EQ(n, 4294967295L);
  // A flag at the end without its value.
  EXPECT_EQ(errorOf({"--frames"}, [](CommandLine& cl) { cl.integer(); }), "--frames needs a value");
}

TEST(CommandLine, WordsAreOneOfTheChoicesOrNamedWithThem) {
  std::string w;
  EXPECT_EQ(errorOf({"--sgm-cost", "census"}, [&](CommandLine& cl) { w = cl.word({"sad", "census"}); }), "");
  EXPECT_EQ(w, "census");
  EXPECT_EQ(errorOf({"--sgm-cost", "foo"}, [](CommandLine& cl) { cl.word({"sad", "census"}); }),
            "--sgm-cost must be sad or census, not foo");
  EXPECT_EQ(errorOf({"--matcher", "SAD"}, [](CommandLine& cl) { cl.word({"sad", "sgm", "bm", "sgbm"}); }),
            "--matcher must be sad, sgm, bm or sgbm, not SAD");
  EXPECT_EQ(errorOf({"--depth"}, [](CommandLine& cl) { cl.word({"stereo", "truth"}); }),
            "--depth needs a value");
}

}  // namespace
}  // namespace stm
