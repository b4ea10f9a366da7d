#include "core/spd_log.h"

#include <Eigen/Eigenvalues>
#include <cmath>

namespace pointcull::service {

FeatureMatrix SpdLog(const FeatureMatrix& c, double min_eigenvalue) {
  Eigen::SelfAdjointEigenSolver<FeatureMatrix> solver(c);
  Eigen::Matrix<double, kFeatureDim, 1> logs = solver.eigenvalues();
  for (int i = 0; i < kFeatureDim; ++i) logs(i) = std::log(std::max(logs(i), min_eigenvalue));
  return solver.eigenvectors() * logs.asDiagonal() * solver.eigenvectors().transpose();
}

FeatureMatrix SymmetricExp(const FeatureMatrix& l) {
  Eigen::SelfAdjointEigenSolver<FeatureMatrix> solver(l);
  Eigen::Matrix<double, kFeatureDim, 1> e = solver.eigenvalues();
  for (int i = 0; i < kFeatureDim; ++i) e(i) = std::exp(e(i));
  return solver.eigenvectors() * e.asDiagonal() * solver.eigenvectors().transpose();
}

LogVector Vectorize(const FeatureMatrix& l) {
  LogVector v{};
  std::size_t k = 0;
  for (int i = 0; i < kFeatureDim; ++i) {
    for (int j = i; j < kFeatureDim; ++j) v[k++] = (i == j ? 1.0 : std::sqrt(2.0)) * l(i, j);
  }
  return v;
}

double LogEuclideanDistance(const LogVector& a, const LogVector& b) {
  double s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return std::sqrt(s);
}

}  // namespace pointcull::service
