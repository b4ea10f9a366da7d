#ifndef POINTCULL_SERVICE_CORE_TRAINING_DATA_H_
#define POINTCULL_SERVICE_CORE_TRAINING_DATA_H_

// Turning labelled views of single objects into training samples the way the server will see them:
// the robot's filter (range, outliers, floor plane, voxels), then the server's clusters and
// descriptors; the view's object is its largest cluster.

#include <optional>
#include <string>
#include <vector>

#include "pointcull/frame_filter.h"
#include "core/frame_pipeline.h"
#include "core/svm_training.h"

namespace pointcull::service {

/// The sample of `view` (a raw sensor frame holding one object), or nothing when no cluster
/// survives. `filter` is reused between calls. With `object`, also the object's points (its
/// cluster's voxels), from which clutter_samples.h makes fragments and merges.
std::optional<TrainingSample> SampleFromView(const PointCloud& view, FrameFilter& filter,
                                             const FramePipeline& pipeline, int label,
                                             const std::string& group,
                                             std::vector<PointXYZRGB>* object = nullptr);

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_CORE_TRAINING_DATA_H_
