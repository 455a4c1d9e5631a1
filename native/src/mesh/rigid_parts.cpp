// Rigid pieces of a mesh of several parts (see autodt/mesh/rigid_parts.h).
#include "autodt/mesh/rigid_parts.h"

#include <Eigen/LU>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>
#include <utility>

#include "autodt/core/error.h"
#include "autodt/io/npy.h"

namespace autodt {
namespace {

// The rigid motion y = x R^T + t taking the rows `rows` of X nearest (least squares) to those of Y
// (Kabsch: the rotation from the SVD of the cross-covariance, a reflection turned into a rotation).
void fit_rigid(const MatrixX3d& X, const MatrixX3d& Y, const std::vector<int>& rows, Eigen::Matrix3d& R,
               Eigen::RowVector3d& t) {
  Eigen::RowVector3d cx = Eigen::RowVector3d::Zero(), cy = Eigen::RowVector3d::Zero();
  for (int i : rows) {
    cx += X.row(i);
    cy += Y.row(i);
  }
  cx /= static_cast<double>(rows.size());
  cy /= static_cast<double>(rows.size());
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (int i : rows) H += (X.row(i) - cx).transpose() * (Y.row(i) - cy);
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
  R = svd.matrixV() * D * svd.matrixU().transpose();
  t = cy - cx * R.transpose();
}

}  // namespace

double part_bend(const MatrixX3d& rest, const std::vector<MatrixX3d>& examples, const std::vector<int>& vertices) {
  if (vertices.empty()) return 0.0;
  Eigen::RowVector3d lo = rest.row(vertices.front()), hi = lo;
  for (int i : vertices) {
    lo = lo.cwiseMin(rest.row(i));
    hi = hi.cwiseMax(rest.row(i));
  }
  const double diagonal = (hi - lo).norm();
  if (!(diagonal > 0)) return 0.0;
  double worst = 0.0;
  for (const MatrixX3d& Y : examples) {
    Eigen::Matrix3d R;
    Eigen::RowVector3d t;
    fit_rigid(rest, Y, vertices, R, t);
    double sum = 0.0;
    for (int i : vertices) sum += (rest.row(i) * R.transpose() + t - Y.row(i)).squaredNorm();
    worst = std::max(worst, std::sqrt(sum / static_cast<double>(vertices.size())) / diagonal);
  }
  return worst;
}

std::vector<int> find_rigid_parts(const MatrixX3d& rest, const std::vector<MatrixX3d>& examples, const PartTies& ties,
                                  const RigidPartOptions& options) {
  if (options.max_vertices < 0) throw UsageError("rigid parts: max_vertices must be 0 or more");
  if (!(options.max_bend >= 0.0 && options.max_bend <= 1.0)) throw UsageError("rigid parts: max_bend must be in [0, 1]");
  for (std::size_t k = 0; k < examples.size(); ++k)
    if (examples[k].rows() != rest.rows())
      throw Error("rigid parts: example " + std::to_string(k) + " has " + std::to_string(examples[k].rows()) +
                  " vertices, the rest shape " + std::to_string(rest.rows()));
  std::vector<int> rigid;
  if (ties.parts <= 1) return rigid;
  std::vector<std::vector<int>> members(ties.parts);
  for (Eigen::Index i = 0; i < ties.part.size(); ++i) members[ties.part(i)].push_back(static_cast<int>(i));
  for (int p = 0; p < ties.parts; ++p) {
    const bool small = static_cast<int>(members[p].size()) <= options.max_vertices;
    if (small || (options.max_bend > 0 && part_bend(rest, examples, members[p]) <= options.max_bend)) rigid.push_back(p);
  }
  return rigid;
}

Eigen::VectorXi rigid_groups(const MatrixX3d& rest, const std::vector<MatrixX3d>& examples, const PartTies& ties,
                             double max_bend) {
  if (!(max_bend >= 0.0 && max_bend <= 1.0)) throw UsageError("rigid groups: max_bend must be in [0, 1]");
  for (std::size_t k = 0; k < examples.size(); ++k)
    if (examples[k].rows() != rest.rows())
      throw Error("rigid groups: example " + std::to_string(k) + " has " + std::to_string(examples[k].rows()) +
                  " vertices, the rest shape " + std::to_string(rest.rows()));
  if (ties.parts <= 1 || max_bend == 0.0 || examples.empty()) return ties.part;
  std::vector<std::vector<int>> members(static_cast<std::size_t>(ties.parts));
  for (Eigen::Index i = 0; i < ties.part.size(); ++i) members[ties.part(i)].push_back(static_cast<int>(i));
  const auto joined = [&](const std::vector<int>& a, const std::vector<int>& b) {
    std::vector<int> out(a);
    out.insert(out.end(), b.begin(), b.end());
    return out;
  };
  std::vector<std::pair<int, int>> tied;
  for (Eigen::Index t = 0; t < ties.edges.rows(); ++t) {
    const int a = ties.part(ties.edges(t, 0)), b = ties.part(ties.edges(t, 1));
    if (a != b) tied.emplace_back(std::min(a, b), std::max(a, b));
  }
  std::sort(tied.begin(), tied.end());
  tied.erase(std::unique(tied.begin(), tied.end()), tied.end());
  std::vector<std::tuple<double, int, int>> order;  // (bend of the two together, part, part)
  for (const auto& [a, b] : tied) {
    const double bend = part_bend(rest, examples, joined(members[a], members[b]));
    if (bend <= max_bend) order.emplace_back(bend, a, b);
  }
  std::sort(order.begin(), order.end());
  std::vector<int> root(static_cast<std::size_t>(ties.parts));
  for (int p = 0; p < ties.parts; ++p) root[p] = p;
  const auto find = [&](int p) {
    while (root[p] != p) p = root[p] = root[root[p]];
    return p;
  };
  std::vector<std::vector<int>> vertices = members;  // of each group, at its root
  for (const auto& [bend, a, b] : order) {
    const int ra = find(a), rb = find(b);
    if (ra == rb) continue;
    std::vector<int> together = joined(vertices[ra], vertices[rb]);
    // Two groups that each move rigidly may still turn against each other: the union is measured again.
    if (part_bend(rest, examples, together) > max_bend) continue;
    root[rb] = ra;
    vertices[ra] = std::move(together);
    vertices[rb].clear();
  }
  Eigen::VectorXi group(ties.part.size());
  std::vector<int> number(static_cast<std::size_t>(ties.parts), -1);
  int count = 0;
  for (Eigen::Index i = 0; i < ties.part.size(); ++i) {
    int& n = number[find(ties.part(i))];
    if (n < 0) n = count++;
    group(i) = n;
  }
  return group;
}

RigidPartCarrier::RigidPartCarrier(const MatrixX3d& rest, const Eigen::VectorXi& part, const std::vector<int>& rigid)
    : rest_(rest) {
  const int nv = static_cast<int>(rest.rows());
  if (part.size() != nv) throw Error("rigid parts: " + std::to_string(part.size()) + " part labels for " + std::to_string(nv) + " vertices");
  const int parts = nv > 0 ? part.maxCoeff() + 1 : 0;
  std::vector<int> piece_of(parts, -1);
  for (std::size_t r = 0; r < rigid.size(); ++r) {
    if (rigid[r] < 0 || rigid[r] >= parts || (r > 0 && rigid[r] <= rigid[r - 1]))
      throw Error("rigid parts: part " + std::to_string(rigid[r]) + " is not one of the mesh's " + std::to_string(parts) +
                  " in ascending order");
    piece_of[rigid[r]] = static_cast<int>(r);
  }
  pieces_.resize(rigid.size());
  for (int i = 0; i < nv; ++i)
    if (piece_of[part(i)] >= 0) pieces_[piece_of[part(i)]].push_back(i);
}

void RigidPartCarrier::carry(MatrixX3d& V) const {
  if (pieces_.empty()) return;
  if (V.rows() != rest_.rows())
    throw Error("rigid parts: a shape of " + std::to_string(V.rows()) + " vertices for a rest of " + std::to_string(rest_.rows()));
  for (const std::vector<int>& piece : pieces_) {
    Eigen::Matrix3d R;
    Eigen::RowVector3d t;
    fit_rigid(rest_, V, piece, R, t);
    for (int i : piece) V.row(i) = rest_.row(i) * R.transpose() + t;
  }
}

void write_rigid_parts(const std::filesystem::path& path, const std::vector<int>& rigid) {
  const std::vector<float> data(rigid.begin(), rigid.end());
  write_npy(path, data, {data.size()});
}

std::vector<int> read_rigid_parts(const std::filesystem::path& path, int part_count) {
  const NpyArray a = read_npy(path);
  if (a.shape.size() != 1) throw Error("rigid parts file " + path.string() + " is not a list [#R]");
  std::vector<int> rigid;
  for (std::size_t k = 0; k < a.data.size(); ++k) {
    const float x = a.data[k];
    if (!(x >= 0 && x < part_count) || x != std::floor(x) || (k > 0 && static_cast<int>(x) <= rigid.back()))
      throw Error("rigid parts file " + path.string() + ": entry " + std::to_string(k) +
                  " is not a part number in ascending order (0.." + std::to_string(part_count - 1) + ")");
    rigid.push_back(static_cast<int>(x));
  }
  return rigid;
}

std::string describe_rigid_parts(const std::vector<int>& rigid, const Eigen::VectorXi& part) {
  if (rigid.empty()) return "no rigid pieces";
  std::vector<char> is_rigid(part.size() > 0 ? part.maxCoeff() + 1 : 0, 0);
  for (int p : rigid) is_rigid[p] = 1;
  int vertices = 0;
  for (Eigen::Index i = 0; i < part.size(); ++i) vertices += is_rigid[part(i)];
  return std::to_string(rigid.size()) + (rigid.size() == 1 ? " rigid piece of " : " rigid pieces of ") +
         std::to_string(vertices) + " vertices";
}

}  // namespace autodt
