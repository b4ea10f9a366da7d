// Writes one synthetic tabletop frame as PCD, for tests that need a frame file of their own.
#include <cstdio>

#include "pointcull/pcd_io.h"
#include "sim/synthetic_scene.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: pointcull_write_test_frame OUT.pcd\n");
    return 2;
  }
  const auto cloud = pointcull::sim::MakeSyntheticTabletop(0, pointcull::sim::SyntheticSceneOptions{});
  const pointcull::Status s = pointcull::SavePcd(argv[1], cloud);
  if (!s.ok()) std::fprintf(stderr, "%s\n", s.ToString().c_str());
  return s.ok() ? 0 : 1;
}
