#ifndef POINTCULL_SERVICE_CORE_CLUTTER_SAMPLES_H_
#define POINTCULL_SERVICE_CORE_CLUTTER_SAMPLES_H_

// Descriptors of what the classifier should call unknown, made from single objects the way a
// segmentation gets clutter wrong: a fragment (an object cut by a plane, a quarter to two thirds of
// it kept: what an occluder or a wrong cut leaves) and a merge (two objects side by side, touching,
// taken as one). The trainer labels them "unknown" (svm_classifier.h).

#include <cstdint>
#include <optional>
#include <random>
#include <span>
#include <vector>

#include "core/covariance_descriptor.h"
#include "pointcull/point_cloud.h"

namespace pointcull::service {

/// A fragment of `object` (its points, voxelized, camera frame), or nothing when fewer than
/// `min_points` remain. Deterministic for `rng`'s state.
std::optional<LogVector> FragmentDescriptor(std::span<const PointXYZRGB> object, std::mt19937_64& rng,
                                            const DescriptorSettings& settings, std::size_t min_points = 40);

/// `b` moved beside `a` (touching its right side, on the same support, at the same depth) and the
/// two described as one object.
LogVector MergeDescriptor(std::span<const PointXYZRGB> a, std::span<const PointXYZRGB> b,
                          const DescriptorSettings& settings);

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_CORE_CLUTTER_SAMPLES_H_
