#ifndef POINTCULL_SERVICE_CORE_SURFACE_PATCHES_H_
#define POINTCULL_SERVICE_CORE_SURFACE_PATCHES_H_

// A voxelized frame cut into small surface patches that never straddle a crease, and the graph of
// which patches touch: what the convexity segmenter (convexity_segmenter.h) decides on.
//
// Why patches and not points: on 1 cm voxels a normal needs a 2 cm neighbourhood, which blurs a
// crease over three or four voxels, so neighbouring points across it differ by 20-45 degrees and a
// point-pair test lets some pairs through. A patch's normal is the mean of its points' normals away
// from the crease, so the test between two patches sees the real angle between the surfaces.
//
// How: smooth faces first (region growing as PCL's RegionGrowing does it: a face grows across
// neighbours whose normals differ by less than smooth_angle_deg, and only from points whose
// surface variation is below max_growing_curvature, so growth stops at creases, where it is high),
// then each face cut into cells of patch_size_m.

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "core/covariance_descriptor.h"
#include "core/voxel_neighbourhood.h"

namespace pointcull::service {

struct SurfacePatchOptions {
  /// Points farther apart than this do not touch (capped by the neighbourhood's radius).
  float tolerance_m = 0.015F;
  /// A face grows between neighbours whose normals differ by less than this.
  float smooth_angle_deg = 20.0F;
  /// Points with a higher surface variation (normals.h) join a face but do not grow it.
  float max_growing_curvature = 0.03F;
  /// Faces are cut into cubic cells of this edge.
  float patch_size_m = 0.04F;
};

struct SurfacePatch {
  std::vector<std::uint32_t> indices;
  std::array<float, 3> centroid{};
  /// Unit mean normal of the patch's points (those below max_growing_curvature, when it has any).
  std::array<float, 3> normal{};
  /// Mean colour of its points, 0..1 a channel.
  std::array<float, 3> colour{};
  std::uint32_t face = 0;
};

/// Two patches that touch, and how many neighbouring point pairs join them.
struct PatchContact {
  std::uint32_t a = 0, b = 0;  // a < b
  std::uint32_t pairs = 0;
};

struct PatchGraph {
  std::vector<SurfacePatch> patches;
  std::vector<PatchContact> contacts;
  std::vector<std::uint32_t> patch_of_point;
};

/// Patches over all `points`; `normals` and `curvature` are EstimateNormals' (one per point).
/// Thread-safety: pure function.
PatchGraph BuildSurfacePatches(std::span<const PointXYZRGB> points, const Neighbourhood& neighbours,
                               std::span<const Normal> normals, std::span<const float> curvature,
                               const SurfacePatchOptions& options);

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_CORE_SURFACE_PATCHES_H_
