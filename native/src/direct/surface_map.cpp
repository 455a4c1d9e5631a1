#include "autodt/direct/surface_map.h"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <string>

#include "autodt/core/error.h"

namespace autodt {
namespace {

// Rows of [position, normal_weight * unit normal] of a mesh normalised as the light field distance
// normalises it; #V by 6.
Eigen::MatrixXd embedding(const MatrixX3d& V, const MatrixX3i& F, double normal_weight, const char* what) {
  if (V.rows() == 0) throw Error(std::string("surface map: the ") + what + " mesh has no vertices");
  if (!V.allFinite()) throw Error(std::string("surface map: the ") + what + " mesh has a coordinate that is not finite");
  if (F.size() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= V.rows()))
    throw Error(std::string("surface map: a face of the ") + what + " mesh refers to a vertex outside it");
  const Eigen::RowVector3d lo = V.colwise().minCoeff(), hi = V.colwise().maxCoeff();
  const double side = (hi - lo).maxCoeff();
  if (!(side > 0)) throw Error(std::string("surface map: the ") + what + " mesh has no extent");
  MatrixX3d normals = MatrixX3d::Zero(V.rows(), 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    // The cross product's length is twice the face's area: area-weighted vertex normals.
    const Eigen::RowVector3d n = (V.row(F(f, 1)) - V.row(F(f, 0))).cross(V.row(F(f, 2)) - V.row(F(f, 0)));
    for (int k = 0; k < 3; ++k) normals.row(F(f, k)) += n;
  }
  Eigen::MatrixXd out(V.rows(), 6);
  const Eigen::RowVector3d centre = 0.5 * (lo + hi);
  for (Eigen::Index v = 0; v < V.rows(); ++v) {
    const double length = normals.row(v).norm();
    out.block<1, 3>(v, 0) = (V.row(v) - centre) / side;
    // An isolated vertex has no normal: it is matched by position alone.
    out.block<1, 3>(v, 3) = length > 0 ? Eigen::RowVector3d(normal_weight * normals.row(v) / length)
                                       : Eigen::RowVector3d::Zero();
  }
  return out;
}

}  // namespace

Eigen::VectorXi map_rest_surfaces(const MatrixX3d& from, const MatrixX3i& from_F, const MatrixX3d& onto,
                                  const MatrixX3i& onto_F, const SurfaceMapOptions& options) {
  if (!(options.normal_weight >= 0) || !std::isfinite(options.normal_weight))
    throw UsageError("surface map: normal_weight must be a finite number >= 0");
  const Eigen::MatrixXd a = embedding(from, from_F, options.normal_weight, "first");
  const Eigen::MatrixXd b = embedding(onto, onto_F, options.normal_weight, "second");
  const Eigen::VectorXd b_norms = b.rowwise().squaredNorm();
  Eigen::VectorXi map(a.rows());
  // |a - b|^2 = |a|^2 + |b|^2 - 2 a.b, a block of rows of `a` at a time as one matrix product.
  constexpr Eigen::Index kBlock = 512;
  for (Eigen::Index begin = 0; begin < a.rows(); begin += kBlock) {
    const Eigen::Index rows = std::min(kBlock, a.rows() - begin);
    const Eigen::MatrixXd d = (-2.0 * a.middleRows(begin, rows) * b.transpose()).rowwise() + b_norms.transpose();
    for (Eigen::Index r = 0; r < rows; ++r) {
      Eigen::Index best = 0;
      d.row(r).minCoeff(&best);
      map(begin + r) = static_cast<int>(best);
    }
  }
  return map;
}

AcapFeatures pull_features(const Eigen::VectorXi& map, const AcapFeatures& onto_features) {
  if (map.size() > 0 && (map.minCoeff() < 0 || map.maxCoeff() >= onto_features.rows()))
    throw Error("surface map: it refers to vertex " + std::to_string(map.maxCoeff()) + " of features with " +
                std::to_string(onto_features.rows()) + " rows");
  AcapFeatures out(map.size(), 9);
  for (Eigen::Index v = 0; v < map.size(); ++v) out.row(v) = onto_features.row(map(v));
  return out;
}

}  // namespace autodt
