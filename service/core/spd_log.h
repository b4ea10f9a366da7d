#ifndef POINTCULL_SERVICE_CORE_SPD_LOG_H_
#define POINTCULL_SERVICE_CORE_SPD_LOG_H_

// Log-Euclidean geometry of symmetric positive definite matrices (Arsigny et al.): the distance
// between covariance descriptors is ||log C1 - log C2||_F. Taking the log once per descriptor turns
// it into a plain Euclidean distance between vectors, which libsvm's RBF kernel then uses as is.

#include <Eigen/Core>
#include <array>

namespace pointcull::service {

inline constexpr int kFeatureDim = 9;
inline constexpr int kLogVectorDim = kFeatureDim * (kFeatureDim + 1) / 2;  // 45

using FeatureMatrix = Eigen::Matrix<double, kFeatureDim, kFeatureDim>;
using LogVector = std::array<double, kLogVectorDim>;

/// Principal matrix logarithm of a symmetric positive definite matrix (eigenvalues are clamped to
/// `min_eigenvalue` first, so the result is always finite).
FeatureMatrix SpdLog(const FeatureMatrix& c, double min_eigenvalue = 1e-12);
/// Matrix exponential of a symmetric matrix (inverse of SpdLog).
FeatureMatrix SymmetricExp(const FeatureMatrix& l);

/// The upper triangle of symmetric `l` (diagonal included, row by row) with off-diagonal entries
/// scaled by sqrt(2): its Euclidean norm equals ||l||_F, so
///   || Vectorize(L1) - Vectorize(L2) ||_2 = || L1 - L2 ||_F.
LogVector Vectorize(const FeatureMatrix& l);

/// ||a - b||_2 of two log vectors: the log-Euclidean distance of their descriptors.
double LogEuclideanDistance(const LogVector& a, const LogVector& b);

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_CORE_SPD_LOG_H_
