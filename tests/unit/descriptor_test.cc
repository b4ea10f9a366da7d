#include <gtest/gtest.h>
#include <svm.h>

#include <Eigen/Cholesky>

#include <cmath>
#include <random>

#include "core/covariance_descriptor.h"
#include "core/spd_log.h"

namespace pointcull::service {
namespace {

FeatureMatrix RandomSpd(std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, 1);
  FeatureMatrix a;
  for (int i = 0; i < kFeatureDim; ++i) {
    for (int j = 0; j < kFeatureDim; ++j) a(i, j) = n(rng);
  }
  return a * a.transpose() + 0.1 * FeatureMatrix::Identity();
}

TEST(CovarianceDescriptorTest, CovarianceOfAKnownPointSet) {
  // Four points: x varies (+-1 around 2), colour and normals fixed except r, which follows x.
  std::vector<PointXYZRGB> points = {{1, 0, 0, 0, 0, 0}, {3, 0, 0, 255, 0, 0},
                                     {1, 0, 0, 0, 0, 0}, {3, 0, 0, 255, 0, 0}};
  std::vector<Normal> normals(4, Normal{0, 0, -1});
  std::vector<std::uint32_t> idx = {0, 1, 2, 3};
  const FeatureMatrix c = ClusterCovariance(points, normals, idx, 0.0);
  // Unbiased: sum of squared deviations 4 over n - 1 = 3.
  EXPECT_NEAR(c(0, 0), 4.0 / 3.0, 1e-12);
  EXPECT_NEAR(c(3, 3), 1.0 / 3.0, 1e-12);  // r in [0, 1]: deviations +-0.5
  EXPECT_NEAR(c(0, 3), 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(c(3, 0), c(0, 3), 0);
  for (int i : {1, 2, 4, 5, 6, 7, 8}) EXPECT_EQ(c(i, i), 0.0);
  const FeatureMatrix regularised = ClusterCovariance(points, normals, idx, 1e-4);
  EXPECT_NEAR(regularised(8, 8), 1e-4, 1e-15);
  EXPECT_GT(regularised.llt().matrixL()(8, 8), 0) << "positive definite after + epsilon I";
}

TEST(SpdLogTest, LogAndExpAreInversesAndSymmetric) {
  for (std::uint32_t seed = 1; seed <= 5; ++seed) {
    const FeatureMatrix c = RandomSpd(seed);
    const FeatureMatrix l = SpdLog(c);
    EXPECT_LT((l - l.transpose()).norm(), 1e-10);
    EXPECT_LT((SymmetricExp(l) - c).norm() / c.norm(), 1e-10);
    EXPECT_LT((SpdLog(SymmetricExp(l)) - l).norm(), 1e-9);
  }
  EXPECT_LT(SpdLog(FeatureMatrix::Identity()).norm(), 1e-15);
}

TEST(SpdLogTest, VectorDistanceIsTheFrobeniusDistanceOfTheLogs) {
  const FeatureMatrix l1 = SpdLog(RandomSpd(7)), l2 = SpdLog(RandomSpd(8));
  EXPECT_NEAR(LogEuclideanDistance(Vectorize(l1), Vectorize(l2)), (l1 - l2).norm(), 1e-10);
  EXPECT_EQ(Vectorize(l1).size(), 45U);
}

// libsvm's own RBF kernel on the vectors is exp(-gamma ||log C1 - log C2||_F^2): a one-support-
// vector model with coefficient 1 and rho 0 has the kernel value as its decision value.
TEST(SpdLogTest, LibsvmRbfOnLogVectorsIsTheLogEuclideanKernel) {
  const FeatureMatrix c1 = RandomSpd(9), c2 = RandomSpd(10);
  const LogVector u = Vectorize(SpdLog(c1)), v = Vectorize(SpdLog(c2));
  auto nodes = [](const LogVector& x) {
    std::vector<svm_node> n;
    for (int i = 0; i < kLogVectorDim; ++i) n.push_back(svm_node{i + 1, x[static_cast<std::size_t>(i)]});
    n.push_back(svm_node{-1, 0});
    return n;
  };
  std::vector<svm_node> sv = nodes(u), query = nodes(v);
  svm_node* sv_list[] = {sv.data()};
  double coef_row[] = {1.0};
  double* coef[] = {coef_row};
  double rho[] = {0.0};
  int labels[] = {1, -1};
  int n_sv[] = {1, 0};
  svm_model model{};
  model.param.svm_type = C_SVC;
  model.param.kernel_type = RBF;
  model.param.gamma = 0.05;
  model.nr_class = 2;
  model.l = 1;
  model.SV = sv_list;
  model.sv_coef = coef;
  model.rho = rho;
  model.label = labels;
  model.nSV = n_sv;
  double decision = 0;
  svm_predict_values(&model, query.data(), &decision);
  const double frobenius = (SpdLog(c1) - SpdLog(c2)).norm();
  EXPECT_NEAR(decision, std::exp(-0.05 * frobenius * frobenius), 1e-12);
}

std::vector<PointXYZRGB> BoxSurface(float sx, float sy, float sz, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<PointXYZRGB> pts;
  for (int i = 0; i < 3000; ++i) {
    const int face = i % 3;
    const float a = u(rng), b = u(rng);
    PointXYZRGB p{};
    if (face == 0) p = {a * sx, b * sy, 0};
    if (face == 1) p = {a * sx, sy, b * sz};
    if (face == 2) p = {0, a * sy, b * sz};
    p.z += 1.5F;
    p.r = static_cast<std::uint8_t>(100 + 50 * face), p.g = 80, p.b = 60;
    pts.push_back(p);
  }
  return pts;
}

TEST(CovarianceDescriptorTest, DistanceIsZeroForIdenticalCloudsAndGrowsWithShapeChange) {
  auto describe = [](const std::vector<PointXYZRGB>& pts) {
    std::vector<Normal> normals(pts.size(), Normal{0, 0, -1});
    std::vector<std::uint32_t> idx(pts.size());
    for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = static_cast<std::uint32_t>(i);
    return DescribeCluster(pts, normals, idx, DescriptorSettings{});
  };
  const LogVector base = describe(BoxSurface(0.3F, 0.2F, 0.25F, 1));
  EXPECT_EQ(LogEuclideanDistance(base, describe(BoxSurface(0.3F, 0.2F, 0.25F, 1))), 0.0);
  double previous = 0;
  for (float stretch : {1.1F, 1.3F, 1.6F, 2.0F}) {
    const double d = LogEuclideanDistance(base, describe(BoxSurface(0.3F * stretch, 0.2F, 0.25F, 1)));
    EXPECT_GT(d, previous) << stretch;
    previous = d;
  }
}

}  // namespace
}  // namespace pointcull::service
