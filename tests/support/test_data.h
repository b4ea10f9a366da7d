#ifndef POINTCULL_TESTS_SUPPORT_TEST_DATA_H_
#define POINTCULL_TESTS_SUPPORT_TEST_DATA_H_

// The one way tests reach the real data in ../shared/data (or $POINTCULL_DATA_DIR). Without it the
// tests that need it are skipped loudly; with POINTCULL_REQUIRE_DATA=1 (CI) they fail instead.

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace pointcull::testing {

/// $POINTCULL_DATA_DIR, else the directory CMake was configured with.
std::string DataDir();
/// DataDir() + "/" + relative.
std::string DataPath(const std::string& relative);
/// True when POINTCULL_REQUIRE_DATA=1.
bool DataRequired();
/// The four real VGA frames of real/ (relative paths).
std::vector<std::string> RealFrameFiles();

}  // namespace pointcull::testing

/// Skips (or, when data is required, fails) the current test if `relative` is not in the data dir.
#define POINTCULL_NEED_DATA(relative)                                                          \
  do {                                                                                         \
    const std::string _pc_path = ::pointcull::testing::DataPath(relative);                     \
    if (!::testing::internal::FilePath(_pc_path).FileOrDirectoryExists()) {                    \
      if (::pointcull::testing::DataRequired()) {                                              \
        FAIL() << "real test data missing: " << _pc_path << " (POINTCULL_REQUIRE_DATA=1)";     \
      }                                                                                        \
      GTEST_SKIP() << "SKIPPED: real test data not found at " << _pc_path                      \
                   << " (set POINTCULL_DATA_DIR)";                                             \
    }                                                                                          \
  } while (0)

#endif  // POINTCULL_TESTS_SUPPORT_TEST_DATA_H_
