#include "autodt/direct/surface_map.h"

#include <Eigen/Geometry>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "autodt/core/error.h"
#include "autodt/mesh/part_ties.h"

namespace autodt {
namespace {

// The smoothing of the first round, per vertex of the mesh moved (a graph Laplacian's smoothing
// length grows with the square root of its weight over the vertex count, so this keeps it the same
// share of the body at any resolution), and its factor from round to round: over 12 rounds from
// about the body's length down to a few edges. Chosen on the generated builds and quadrupeds and
// cat <-> lion (rounds of 4, 6, 10, 12; first weights 300 to 3000 at 5-7k vertices; factors 0.4 to 0.7).
constexpr double kFirstStiffnessPerVertex = 1.0 / 6.0;
constexpr double kStiffnessFactor = 0.7;

// Positions normalised as the light field distance normalises them; #V by 3.
MatrixX3d normalised(const MatrixX3d& V, const MatrixX3i& F, const char* what) {
  if (V.rows() == 0) throw Error(std::string("surface map: the ") + what + " mesh has no vertices");
  if (!V.allFinite()) throw Error(std::string("surface map: the ") + what + " mesh has a coordinate that is not finite");
  if (F.size() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= V.rows()))
    throw Error(std::string("surface map: a face of the ") + what + " mesh refers to a vertex outside it");
  const Eigen::RowVector3d lo = V.colwise().minCoeff(), hi = V.colwise().maxCoeff();
  const double side = (hi - lo).maxCoeff();
  if (!(side > 0)) throw Error(std::string("surface map: the ") + what + " mesh has no extent");
  return (V.rowwise() - 0.5 * (lo + hi)) / side;
}

// Rows of [position, normal_weight * unit normal]; #P by 6.
Eigen::MatrixXd embedding(const MatrixX3d& P, const MatrixX3i& F, double normal_weight) {
  MatrixX3d normals = MatrixX3d::Zero(P.rows(), 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    // The cross product's length is twice the face's area: area-weighted vertex normals.
    const Eigen::RowVector3d n = (P.row(F(f, 1)) - P.row(F(f, 0))).cross(P.row(F(f, 2)) - P.row(F(f, 0)));
    for (int k = 0; k < 3; ++k) normals.row(F(f, k)) += n;
  }
  Eigen::MatrixXd out(P.rows(), 6);
  for (Eigen::Index v = 0; v < P.rows(); ++v) {
    const double length = normals.row(v).norm();
    out.block<1, 3>(v, 0) = P.row(v);
    // An isolated vertex has no normal: it is matched by position alone.
    out.block<1, 3>(v, 3) = length > 0 ? Eigen::RowVector3d(normal_weight * normals.row(v) / length)
                                       : Eigen::RowVector3d::Zero();
  }
  return out;
}

// For each row of a, the index of the nearest row of b (Euclidean).
Eigen::VectorXi nearest_rows(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  const Eigen::VectorXd b_norms = b.rowwise().squaredNorm();
  Eigen::VectorXi nearest(a.rows());
  // |a - b|^2 = |a|^2 + |b|^2 - 2 a.b for a block of rows of `a` at a time as one matrix product, laid
  // out so that each row's distances are one contiguous column that stays in cache.
  constexpr Eigen::Index kBlock = 64;
  for (Eigen::Index begin = 0; begin < a.rows(); begin += kBlock) {
    const Eigen::Index rows = std::min(kBlock, a.rows() - begin);
    const Eigen::MatrixXd d = (-2.0 * b * a.middleRows(begin, rows).transpose()).colwise() + b_norms;
    for (Eigen::Index r = 0; r < rows; ++r) {
      Eigen::Index best = 0;
      d.col(r).minCoeff(&best);
      nearest(begin + r) = static_cast<int>(best);
    }
  }
  return nearest;
}

// The graph Laplacian of a triangle mesh's edges and its ties between parts (each weight 1): #V by #V.
Eigen::SparseMatrix<double> graph_laplacian(Eigen::Index vertices, const MatrixX3i& F, const TieEdges& ties) {
  std::vector<std::pair<int, int>> edges;
  edges.reserve(static_cast<size_t>(F.rows()) * 3 + static_cast<size_t>(ties.rows()));
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) edges.emplace_back(std::minmax(F(f, k), F(f, (k + 1) % 3)));
  for (Eigen::Index t = 0; t < ties.rows(); ++t) edges.emplace_back(ties(t, 0), ties(t, 1));
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(edges.size() * 4);
  for (const auto& [i, j] : edges) {
    entries.emplace_back(i, j, -1.0);
    entries.emplace_back(j, i, -1.0);
    entries.emplace_back(i, i, 1.0);
    entries.emplace_back(j, j, 1.0);
  }
  Eigen::SparseMatrix<double> L(vertices, vertices);
  L.setFromTriplets(entries.begin(), entries.end());
  return L;
}

// X (#X by 3, faces F) moved onto Y (faces G), both normalised: steps 1 and 2 of surface_map.h.
MatrixX3d aligned(MatrixX3d X, const MatrixX3i& F, const TieEdges& ties, const MatrixX3d& Y, const MatrixX3i& G,
                  const SurfaceMapOptions& options) {
  if (options.alignment_rounds == 0) return X;
  const Eigen::RowVector3d x_side = X.colwise().maxCoeff() - X.colwise().minCoeff();
  const Eigen::RowVector3d y_side = Y.colwise().maxCoeff() - Y.colwise().minCoeff();
  for (int c = 0; c < 3; ++c)
    if (x_side(c) > 0) X.col(c) *= y_side(c) / x_side(c);  // a flat mesh stays flat along its flat axis

  const Eigen::SparseMatrix<double> L = graph_laplacian(X.rows(), F, ties);
  const Eigen::MatrixXd y = embedding(Y, G, options.normal_weight);
  double stiffness = kFirstStiffnessPerVertex * static_cast<double>(X.rows());
  for (int round = 0; round < options.alignment_rounds; ++round, stiffness *= kStiffnessFactor) {
    const Eigen::MatrixXd x = embedding(X, F, options.normal_weight);
    const Eigen::VectorXi to_y = nearest_rows(x, y), to_x = nearest_rows(y, x);
    // Each vertex's pairs, both ways: their summed displacements and their count.
    MatrixX3d pulls = Y(to_y, Eigen::all) - X;
    Eigen::VectorXd pairs = Eigen::VectorXd::Ones(X.rows());
    for (Eigen::Index u = 0; u < Y.rows(); ++u) {
      pulls.row(to_x(u)) += Y.row(u) - X.row(to_x(u));
      pairs(to_x(u)) += 1;
    }
    // The displacement field D minimising sum_v pairs_v |D_v - pulls_v / pairs_v|^2 + stiffness
    // tr(D' L D): (diag(pairs) + stiffness L) D = pulls.
    Eigen::SparseMatrix<double> system = stiffness * L;
    for (Eigen::Index v = 0; v < X.rows(); ++v) system.coeffRef(v, v) += pairs(v);
    const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(system);
    if (solver.info() != Eigen::Success) throw Error("surface map: the alignment's smoothing could not be factored");
    X += solver.solve(pulls);
  }
  return X;
}

// Per vertex, the group of each part (given, checked to hold whole parts), or each part as a group.
Eigen::VectorXi part_groups(const Eigen::VectorXi& given, const Eigen::VectorXi& part, const char* what) {
  if (given.size() == 0) return part;
  if (given.size() != part.size() || given.minCoeff() < 0)
    throw Error(std::string("surface map: the ") + what + " mesh's rigid groups have " + std::to_string(given.size()) +
                " labels for " + std::to_string(part.size()) + " vertices or a negative one");
  std::vector<int> group_of_part(static_cast<std::size_t>(part.maxCoeff()) + 1, -1);
  for (Eigen::Index v = 0; v < part.size(); ++v) {
    int& g = group_of_part[part(v)];
    if (g >= 0 && g != given(v))
      throw Error(std::string("surface map: the ") + what + " mesh's rigid groups split part " + std::to_string(part(v)));
    g = given(v);
  }
  return given;
}

std::vector<std::vector<int>> members_of(const Eigen::VectorXi& labels) {
  std::vector<std::vector<int>> members(static_cast<std::size_t>(labels.maxCoeff()) + 1);
  for (Eigen::Index v = 0; v < labels.size(); ++v) members[labels(v)].push_back(static_cast<int>(v));
  return members;
}

}  // namespace

Eigen::VectorXi map_rest_surfaces(const MatrixX3d& from, const MatrixX3i& from_F, const MatrixX3d& onto,
                                  const MatrixX3i& onto_F, const SurfaceMapOptions& options,
                                  const SurfaceMapParts& parts) {
  if (!(options.normal_weight >= 0) || !std::isfinite(options.normal_weight))
    throw UsageError("surface map: normal_weight must be a finite number >= 0");
  if (options.alignment_rounds < 0) throw UsageError("surface map: alignment_rounds must be >= 0");
  const MatrixX3d b = normalised(onto, onto_F, "second");
  if (parts.from_ties.rows() > 0) check_ties(parts.from_ties, static_cast<int>(from.rows()), "surface map: the first mesh's ties");
  const MatrixX3d a = aligned(normalised(from, from_F, "first"), from_F, parts.from_ties, b, onto_F, options);
  const Eigen::MatrixXd ea = embedding(a, from_F, options.normal_weight), eb = embedding(b, onto_F, options.normal_weight);
  Eigen::VectorXi map = nearest_rows(ea, eb);
  const Eigen::VectorXi from_part = mesh_parts(from_F, static_cast<int>(from.rows()));
  const Eigen::VectorXi onto_part = mesh_parts(onto_F, static_cast<int>(onto.rows()));
  if (from_part.maxCoeff() == 0 || onto_part.maxCoeff() == 0) return map;
  // Parts with parts, so that a hoof's vertices do not split between the other's hoof and the foot
  // inside it; by position alone: on a part smaller than the normal term's reach (a finger's piece is
  // 0.01 of the body, a normal distance up to 0.3) the normals would choose, pairing each side of a
  // piece with the like-facing side of a neighbouring piece.
  // 1. Each rigid group of `from` goes with the group of `onto` that shares most of both: the share
  //    of its vertices whose nearest lies in that group plus the share of that group's vertices whose
  //    nearest lies in it (both ways, so that a small group is not taken by a large neighbour its
  //    vertices happen to be near: a finger's segment by the joint piece of the next one).
  // 2. Each of its parts goes whole onto the part of that group most of its vertices find there (the
  //    lowest on a tie), and each vertex onto its nearest there in position and normal.
  const Eigen::VectorXi from_group = part_groups(parts.from_groups, from_part, "first");
  const Eigen::VectorXi onto_group = part_groups(parts.onto_groups, onto_part, "second");
  const auto from_members = members_of(from_group), onto_members = members_of(onto_group);
  const Eigen::VectorXi a_to_b = nearest_rows(a, b), b_to_a = nearest_rows(b, a);
  Eigen::MatrixXd shared = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(from_members.size()),
                                                 static_cast<Eigen::Index>(onto_members.size()));
  for (Eigen::Index v = 0; v < a.rows(); ++v)
    shared(from_group(v), onto_group(a_to_b(v))) += 1.0 / static_cast<double>(from_members[from_group(v)].size());
  for (Eigen::Index u = 0; u < b.rows(); ++u)
    shared(from_group(b_to_a(u)), onto_group(u)) += 1.0 / static_cast<double>(onto_members[onto_group(u)].size());
  const auto parts_from = members_of(from_part), parts_onto = members_of(onto_part);
  for (const std::vector<int>& rows : parts_from) {
    Eigen::Index h = 0;
    shared.row(from_group(rows.front())).maxCoeff(&h);
    const std::vector<int>& candidates = onto_members[static_cast<std::size_t>(h)];
    const Eigen::VectorXi nearest = nearest_rows(a(rows, Eigen::all), b(candidates, Eigen::all));
    std::vector<int> votes(parts_onto.size(), 0);
    for (Eigen::Index k = 0; k < nearest.size(); ++k) ++votes[onto_part(candidates[nearest(k)])];
    const int q = static_cast<int>(std::max_element(votes.begin(), votes.end()) - votes.begin());
    const Eigen::VectorXi within = nearest_rows(ea(rows, Eigen::all), eb(parts_onto[q], Eigen::all));
    for (std::size_t k = 0; k < rows.size(); ++k) map(rows[k]) = parts_onto[q][within(static_cast<Eigen::Index>(k))];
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
