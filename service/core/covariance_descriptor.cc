#include "core/covariance_descriptor.h"

namespace pointcull::service {

FeatureMatrix ClusterCovariance(std::span<const PointXYZRGB> points, std::span<const Normal> normals,
                                std::span<const std::uint32_t> indices, double epsilon) {
  using Vec9 = Eigen::Matrix<double, kFeatureDim, 1>;
  auto feature = [&](std::uint32_t i) {
    const PointXYZRGB& p = points[i];
    const Normal& n = normals[i];
    Vec9 f;
    f << p.x, p.y, p.z, p.r / 255.0, p.g / 255.0, p.b / 255.0, n.x, n.y, n.z;
    return f;
  };
  // Two passes (mean, then centred products): stable for clusters metres from the origin.
  Vec9 mean = Vec9::Zero();
  for (std::uint32_t i : indices) mean += feature(i);
  mean /= static_cast<double>(indices.size());
  FeatureMatrix c = FeatureMatrix::Zero();
  for (std::uint32_t i : indices) {
    const Vec9 d = feature(i) - mean;
    c.selfadjointView<Eigen::Lower>().rankUpdate(d);
  }
  c = c.selfadjointView<Eigen::Lower>();
  c /= static_cast<double>(indices.size() - 1);
  c += epsilon * FeatureMatrix::Identity();
  return c;
}

LogVector DescribeCluster(std::span<const PointXYZRGB> points, std::span<const Normal> normals,
                          std::span<const std::uint32_t> indices, const DescriptorSettings& settings) {
  return Vectorize(SpdLog(ClusterCovariance(points, normals, indices, settings.epsilon)));
}

}  // namespace pointcull::service
