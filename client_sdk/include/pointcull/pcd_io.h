#ifndef POINTCULL_PCD_IO_H_
#define POINTCULL_PCD_IO_H_

/// \file
/// Reading and writing PCD files (PCL's format, any of its ascii/binary/binary_compressed forms)
/// into the SDK's own PointCloud, for recordings, replays and tests.

#include <cstdint>
#include <string>
#include <vector>

#include "pointcull/export.h"
#include "pointcull/point_cloud.h"
#include "pointcull/status.h"

namespace pointcull {

/// Loads x y z and rgb/rgba of a PCD file; an organized file stays organized (NaN pixels kept).
/// When `labels` is given and the file has a `label` field, fills one label per point (else
/// clears it). Thread-safety: safe to call concurrently.
POINTCULL_EXPORT Result<PointCloud> LoadPcd(const std::string& path, std::vector<std::uint32_t>* labels = nullptr);

/// Writes `cloud` as a binary_compressed PCD file, with a `label` field when `labels` is given
/// (one per point). Thread-safety: safe to call concurrently for distinct paths.
POINTCULL_EXPORT Status SavePcd(const std::string& path, const PointCloud& cloud,
                                const std::vector<std::uint32_t>* labels = nullptr);

}  // namespace pointcull

#endif  // POINTCULL_PCD_IO_H_
