#include "pointcull/pcd_io.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <exception>

#include "pointcull/pcl_adapter.h"

namespace pointcull {
namespace {

bool HasField(const pcl::PCLPointCloud2& blob, const char* name) {
  return std::any_of(blob.fields.begin(), blob.fields.end(),
                     [name](const pcl::PCLPointField& f) { return f.name == name; });
}

}  // namespace

Result<PointCloud> LoadPcd(const std::string& path, std::vector<std::uint32_t>* labels) {
  try {
    pcl::PCLPointCloud2 blob;
    pcl::PCDReader reader;
    if (reader.read(path, blob) != 0) {
      return Status(ErrorCode::kIo, "cannot read PCD file " + path);
    }
    if (!HasField(blob, "x") || !HasField(blob, "y") || !HasField(blob, "z")) {
      return Status(ErrorCode::kCorrupt, "PCD file " + path + " has no x y z fields");
    }
    pcl::PointCloud<pcl::PointXYZRGBA> cloud;
    pcl::fromPCLPointCloud2(blob, cloud);
    PointCloud out = FromPcl(cloud);
    if (!HasField(blob, "rgb") && !HasField(blob, "rgba")) {
      for (PointXYZRGB& p : out.points) p.r = p.g = p.b = 128;
    }
    if (labels != nullptr) {
      labels->clear();
      if (HasField(blob, "label")) {
        pcl::PointCloud<pcl::PointXYZL> labelled;
        pcl::fromPCLPointCloud2(blob, labelled);
        labels->reserve(labelled.size());
        for (const auto& p : labelled) labels->push_back(p.label);
      }
    }
    return out;
  } catch (const std::exception& e) {
    return Status(ErrorCode::kIo, "reading " + path + ": " + e.what());
  }
}

Status SavePcd(const std::string& path, const PointCloud& cloud,
               const std::vector<std::uint32_t>* labels) {
  try {
    pcl::PCDWriter writer;
    int rc = 0;
    if (labels != nullptr) {
      if (labels->size() != cloud.size()) {
        return Status(ErrorCode::kInvalidArgument, "one label per point is needed");
      }
      auto pcl_cloud = ToPcl<pcl::PointXYZRGBL>(cloud);
      for (std::size_t i = 0; i < cloud.size(); ++i) pcl_cloud[i].label = (*labels)[i];
      rc = writer.writeBinaryCompressed(path, pcl_cloud);
    } else {
      rc = writer.writeBinaryCompressed(path, ToPcl<pcl::PointXYZRGB>(cloud));
    }
    if (rc != 0) return Status(ErrorCode::kIo, "cannot write PCD file " + path);
    return Status();
  } catch (const std::exception& e) {
    return Status(ErrorCode::kIo, "writing " + path + ": " + e.what());
  }
}

}  // namespace pointcull
