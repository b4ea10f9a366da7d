#include "support/test_data.h"

#include <cstdlib>
#include <cstring>

namespace pointcull::testing {

std::string DataDir() {
  if (const char* env = std::getenv("POINTCULL_DATA_DIR"); env != nullptr && *env != '\0') {
    return env;
  }
  return POINTCULL_CONFIGURED_DATA_DIR;
}

std::string DataPath(const std::string& relative) { return DataDir() + "/" + relative; }

bool DataRequired() {
  const char* env = std::getenv("POINTCULL_REQUIRE_DATA");
  return env != nullptr && std::strcmp(env, "1") == 0;
}

std::vector<std::string> RealFrameFiles() {
  return {"real/milk_cartoon_all_small_clorox.pcd", "real/table_scene_mug_stereo_textured.pcd",
          "real/office1.pcd", "real/milk_color.pcd"};
}

}  // namespace pointcull::testing
