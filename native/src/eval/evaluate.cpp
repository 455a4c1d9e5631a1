#include "autodt/eval/evaluate.h"
#include "autodt/mesh/part_ties.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <limits>
#include <map>

#include "autodt/core/error.h"
#include "autodt/mesh/shape_set.h"

namespace fs = std::filesystem;

namespace autodt::eval {
namespace {

double mean_distance(const MatrixX3d& a, const MatrixX3d& b) { return (a - b).rowwise().norm().mean(); }

// Mesh files of a folder by stem, natural order.
std::map<std::string, fs::path> meshes_by_stem(const fs::path& folder, const std::string& role) {
  if (!fs::exists(folder)) throw Error(role + " " + folder.string() + ": no such folder");
  if (!fs::is_directory(folder)) throw Error(role + " " + folder.string() + " is not a folder");
  std::map<std::string, fs::path> out;
  for (const auto& entry : fs::directory_iterator(folder)) {
    if (!entry.is_regular_file() || !is_mesh_file(entry.path())) continue;
    const std::string stem = entry.path().stem().string();
    auto [it, inserted] = out.emplace(stem, entry.path());
    if (!inserted)
      throw Error(role + " " + folder.string() + " has two meshes named " + stem + ": " +
                  it->second.filename().string() + " and " + entry.path().filename().string());
  }
  return out;
}

}  // namespace

double unit_cube_scale(const MatrixX3d& truth) {
  if (truth.rows() == 0) throw Error("truth has no vertices");
  const double side = (truth.colwise().maxCoeff() - truth.colwise().minCoeff()).maxCoeff();
  if (!(side > 0)) throw Error("truth has no extent (all vertices coincide)");
  return 1.0 / side;
}

MatrixX3d rigid_align(const MatrixX3d& moving, const MatrixX3d& fixed) {
  const Eigen::RowVector3d cm = moving.colwise().mean(), cf = fixed.colwise().mean();
  const MatrixX3d m = moving.rowwise() - cm, f = fixed.rowwise() - cf;
  const Eigen::Matrix3d H = m.transpose() * f;  // sum of m_i f_i^T
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixV() * svd.matrixU().transpose()).determinant() < 0) D(2, 2) = -1;  // no reflection
  const Eigen::Matrix3d R = svd.matrixV() * D * svd.matrixU().transpose();        // f ~ R m
  return (m * R.transpose()).rowwise() + cf;
}

std::vector<std::vector<int>> part_neighbours(const MatrixX3d& V, const Eigen::VectorXi& parts, int count) {
  const int n_parts = parts.size() > 0 ? parts.maxCoeff() + 1 : 0;
  if (n_parts <= 1) return {};
  std::vector<std::vector<int>> members(static_cast<std::size_t>(n_parts));
  for (Eigen::Index v = 0; v < parts.size(); ++v) members[static_cast<std::size_t>(parts(v))].push_back(static_cast<int>(v));
  constexpr std::size_t kSamples = 40;
  std::vector<std::vector<int>> out(members.size());
  std::vector<std::pair<double, int>> nearest;
  for (std::size_t k = 0; k < members.size(); ++k) {
    const std::vector<int>& own = members[k];
    const std::size_t step = std::max<std::size_t>(1, own.size() / kSamples);
    nearest.clear();
    for (Eigen::Index v = 0; v < V.rows(); ++v) {
      if (static_cast<std::size_t>(parts(v)) == k) continue;
      double d2 = INFINITY;
      for (std::size_t a = 0; a < own.size(); a += step) d2 = std::min(d2, (V.row(v) - V.row(own[a])).squaredNorm());
      nearest.emplace_back(d2, static_cast<int>(v));
    }
    const std::size_t keep = std::min(nearest.size(), static_cast<std::size_t>(std::max(count, 0)));
    std::partial_sort(nearest.begin(), nearest.begin() + static_cast<std::ptrdiff_t>(keep), nearest.end());
    for (std::size_t a = 0; a < keep; ++a) out[k].push_back(nearest[a].second);
  }
  return out;
}

ShapeError shape_error(const MatrixX3d& prediction, const MatrixX3d& truth, const std::string& name,
                       const Eigen::VectorXi* parts, const std::vector<std::vector<int>>* neighbours) {
  const std::string what = name.empty() ? std::string("prediction") : "prediction " + name;
  if (prediction.rows() != truth.rows())
    throw Error(what + " has " + std::to_string(prediction.rows()) + " vertices, its truth has " +
                std::to_string(truth.rows()) + " (a prediction must have the target's connectivity)");
  const double s = unit_cube_scale(truth);
  const MatrixX3d t = truth * s, p = prediction * s;
  const MatrixX3d centred = p.rowwise() + (t.colwise().mean() - p.colwise().mean());
  ShapeError e;
  e.name = name;
  e.error = mean_distance(centred, t);
  const MatrixX3d aligned = rigid_align(p, t);
  e.error_rigid = mean_distance(aligned, t);
  if (parts && parts->size() == t.rows() && parts->maxCoeff() > 0) {
    std::vector<double> sum(static_cast<std::size_t>(parts->maxCoeff()) + 1, 0.0), count(sum.size(), 0.0);
    for (Eigen::Index v = 0; v < t.rows(); ++v) {
      sum[(*parts)(v)] += (aligned.row(v) - t.row(v)).norm();
      count[(*parts)(v)] += 1;
    }
    for (std::size_t k = 0; k < sum.size(); ++k) e.part_error_rigid.push_back(sum[k] / count[k]);
    if (neighbours) {
      for (const std::vector<int>& near : *neighbours) {
        double total = 0;
        for (const int v : near) total += (aligned.row(v) - t.row(v)).norm();
        e.part_neighbour_error_rigid.push_back(near.empty() ? 0.0 : total / static_cast<double>(near.size()));
      }
    }
  }
  return e;
}

Evaluation evaluate_folders(const fs::path& prediction_folder, const fs::path& truth_folder) {
  const auto truth = meshes_by_stem(truth_folder, "truth");
  const auto pred = meshes_by_stem(prediction_folder, "prediction");
  if (truth.empty()) throw Error("truth " + truth_folder.string() + " holds no mesh files");
  std::vector<std::string> names;
  for (const auto& [stem, path] : truth) {
    if (!pred.count(stem))
      throw Error("prediction for " + path.filename().string() + " missing: no " + stem + ".* in " +
                  prediction_folder.string());
    names.push_back(stem);
  }
  std::sort(names.begin(), names.end(), natural_less);
  Evaluation out;
  std::vector<std::vector<int>> neighbours;  // of the first truth's parts, for every shape
  for (const auto& [stem, path] : pred)
    if (!truth.count(stem)) out.unmatched_predictions.push_back(path.filename().string());
  for (const auto& stem : names) {
    const Mesh t = read_mesh(truth.at(stem));
    const Mesh p = read_mesh(pred.at(stem));
    if (p.V.rows() != t.V.rows())
      throw Error("prediction " + pred.at(stem).string() + " has " + std::to_string(p.V.rows()) + " vertices, truth " +
                  truth.at(stem).string() + " has " + std::to_string(t.V.rows()));
    const Eigen::VectorXi parts = mesh_parts(t.F, static_cast<int>(t.V.rows()));
    if (stem == names.front()) neighbours = part_neighbours(t.V, parts, kPartNeighbours);
    ShapeError e = shape_error(p.V, t.V, truth.at(stem).filename().string(), &parts, &neighbours);
    out.mean_error += e.error;
    out.mean_error_rigid += e.error_rigid;
    if (out.part_mean_error_rigid.empty()) out.part_mean_error_rigid.assign(e.part_error_rigid.size(), 0.0);
    if (e.part_error_rigid.size() != out.part_mean_error_rigid.size())
      throw Error("truth " + truth.at(stem).string() + " has another part structure than the truth before it");
    for (std::size_t k = 0; k < e.part_error_rigid.size(); ++k) out.part_mean_error_rigid[k] += e.part_error_rigid[k];
    if (out.part_neighbour_error_rigid.empty()) out.part_neighbour_error_rigid.assign(e.part_neighbour_error_rigid.size(), 0.0);
    for (std::size_t k = 0; k < e.part_neighbour_error_rigid.size(); ++k)
      out.part_neighbour_error_rigid[k] += e.part_neighbour_error_rigid[k];
    out.per_shape.push_back(std::move(e));
  }
  out.mean_error /= static_cast<double>(names.size());
  out.mean_error_rigid /= static_cast<double>(names.size());
  for (double& x : out.part_mean_error_rigid) x /= static_cast<double>(names.size());
  for (double& x : out.part_neighbour_error_rigid) x /= static_cast<double>(names.size());
  return out;
}

double bounding_box_diagonal(const MatrixX3d& V) {
  if (V.rows() == 0) return 0;
  return (V.colwise().maxCoeff() - V.colwise().minCoeff()).norm();
}

double sequence_jitter(const std::vector<MatrixX3d>& frames, double scale) {
  if (frames.size() < 3)
    throw Error("jitter needs at least 3 frames, got " + std::to_string(frames.size()));
  if (!(scale > 0)) throw Error("jitter scale must be positive");
  double sum = 0;
  for (std::size_t t = 1; t + 1 < frames.size(); ++t) {
    for (std::size_t k : {t - 1, t + 1})
      if (frames[k].rows() != frames[t].rows())
        throw Error("frame " + std::to_string(k) + " has " + std::to_string(frames[k].rows()) + " vertices, frame " +
                    std::to_string(t) + " has " + std::to_string(frames[t].rows()));
    sum += (frames[t - 1] - 2 * frames[t] + frames[t + 1]).rowwise().norm().mean();
  }
  return sum / static_cast<double>(frames.size() - 2) / scale;
}

SequenceJitter evaluate_sequence(const fs::path& prediction_folder, const fs::path& source_folder,
                                 const MatrixX3d& source_rest, const MatrixX3d& target_rest) {
  const auto source = meshes_by_stem(source_folder, "source sequence");
  const auto pred = meshes_by_stem(prediction_folder, "prediction");
  if (source.size() < 3)
    throw Error("source sequence " + source_folder.string() + " holds " + std::to_string(source.size()) +
                " meshes; jitter needs at least 3 frames");
  std::vector<std::string> names;
  for (const auto& [stem, path] : source) {
    if (!pred.count(stem))
      throw Error("prediction for frame " + path.filename().string() + " missing: no " + stem + ".* in " +
                  prediction_folder.string());
    names.push_back(stem);
  }
  std::sort(names.begin(), names.end(), natural_less);
  std::vector<MatrixX3d> source_frames, pred_frames;
  for (const auto& stem : names) {
    source_frames.push_back(read_mesh(source.at(stem)).V);
    pred_frames.push_back(read_mesh(pred.at(stem)).V);
    if (source_frames.back().rows() != source_rest.rows())
      throw Error("source frame " + source.at(stem).string() + " has " + std::to_string(source_frames.back().rows()) +
                  " vertices, the source rest has " + std::to_string(source_rest.rows()));
    if (pred_frames.back().rows() != target_rest.rows())
      throw Error("prediction " + pred.at(stem).string() + " has " + std::to_string(pred_frames.back().rows()) +
                  " vertices, the target rest has " + std::to_string(target_rest.rows()));
  }
  SequenceJitter out;
  out.frames = static_cast<int>(names.size());
  out.source = sequence_jitter(source_frames, bounding_box_diagonal(source_rest));
  out.prediction = sequence_jitter(pred_frames, bounding_box_diagonal(target_rest));
  out.ratio = out.source > 0 ? out.prediction / out.source
                             : (out.prediction > 0 ? std::numeric_limits<double>::infinity() : 1.0);
  return out;
}

}  // namespace autodt::eval
