// gtest main for tests that read ../shared/data: the path is an argument (--data DIR), with the build's
// default (the repository's sibling shared/data), and STM_DATA_DIR in the environment as a fallback.
#include <cstdlib>
#include <cstring>
#include <string>

#include <gtest/gtest.h>

std::string g_data_dir = STM_DEFAULT_DATA_DIR;

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  if (const char* env = std::getenv("STM_DATA_DIR")) g_data_dir = env;
  for (int i = 1; i + 1 < argc; ++i)
    if (std::strcmp(argv[i], "--data") == 0) g_data_dir = argv[i + 1];
  return RUN_ALL_TESTS();
}
