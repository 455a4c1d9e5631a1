#include "vcgan/prepare.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cmath>

#include "autodt/core/error.h"
#include "vcgan/features.h"

namespace autodt::vcgan {

PreparedSet prepare_set(const std::string& role, const ShapeSet& set, int rest_index, const ProxyConfig& proxy,
                        const PartsConfig& parts, int threads, StageReporter& reporter) {
  if (set.size() < 2) throw Error("the " + role + " set has " + std::to_string(set.size()) + " shape(s); training needs at least 2");
  if (rest_index < 0 || rest_index >= set.size()) {
    throw UsageError("rest shape index " + std::to_string(rest_index) + " is outside the " + role + " set (0.." +
                     std::to_string(set.size() - 1) + ")");
  }
  const std::string rest_what =
      "the " + role + " set's rest shape " +
      (rest_index < static_cast<int>(set.paths.size()) ? set.paths[rest_index].string()
                                                        : (set.names.empty() ? std::to_string(rest_index) : set.names[rest_index]));
  check_rest_shape(set.shapes[rest_index], set.F, rest_what);
  PreparedSet p;
  p.role = role;
  p.full_rest = rounded_rest(set.shapes[rest_index]);
  p.full_F = set.F;
  p.full_ties = part_ties(p.full_rest, set.F, {}, rest_what);
  keep_steady_ties(p.full_ties, p.full_rest, set.shapes, parts.tie_stretch, "the " + role + " set");
  if (parts.rigid) p.rigid = find_rigid_parts(p.full_rest, set.shapes, p.full_ties, {parts.rigid_vertices, parts.rigid_bend});
  if (p.full_ties.parts > 1)
    reporter.message("the " + role + " set's mesh has " + describe_parts(p.full_ties) + "; " +
                     describe_rigid_parts(p.rigid, p.full_ties.part) +
                     (parts.rigid ? " (rigid bodies in a transfer)" : " (parts.rigid 0)"));
  const auto start = std::chrono::steady_clock::now();
  p.proxy = make_proxy(p.full_rest, set.F, {proxy.vertices});
  if (!p.proxy.is_identity()) {
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    char line[200];
    std::snprintf(line, sizeof line, "the %s set's %d-vertex mesh: training on a proxy of %d vertices (simplified and mapped in %.1f s)",
                  role.c_str(), set.vertex_count(), p.proxy.vertex_count(), seconds);
    reporter.message(line);
  }
  p.rest = proxy_shape(p.proxy, p.full_rest);
  p.F = p.proxy.F;
  const std::vector<MatrixX3d> proxy_shapes = p.proxy.is_identity() ? std::vector<MatrixX3d>{} : proxy_shape_set(p.proxy, set).shapes;
  const std::vector<MatrixX3d>& shapes = p.proxy.is_identity() ? set.shapes : proxy_shapes;  // on the mesh trained on
  if (p.proxy.is_identity()) {
    p.ties = p.full_ties.edges;
    p.groups = rigid_groups(p.rest, shapes, p.full_ties, parts.group_bend);
  } else {
    PartTies proxy_ties = part_ties(p.rest, p.F, {}, rest_what + " (its proxy)");
    keep_steady_ties(proxy_ties, p.rest, shapes, parts.tie_stretch, "the " + role + " set's proxy");
    p.groups = rigid_groups(p.rest, shapes, proxy_ties, parts.group_bend);
    p.ties = std::move(proxy_ties.edges);
  }
  if (p.full_ties.parts > 1 && parts.group_bend > 0) {
    const int groups = p.groups.size() > 0 ? p.groups.maxCoeff() + 1 : 0;
    reporter.message("the " + role + " set's parts move as " + std::to_string(groups) + " rigid group" +
                     (groups == 1 ? "" : "s") + " in its shapes (parts.group_bend), which direct transfer's surface "
                     "map pairs with the other's");
  }
  p.mean = std::make_shared<NeighbourMean>(NeighbourMean::from_faces(p.F, p.proxy.vertex_count(), p.ties));
  p.record.rest_name = set.names.empty() ? std::to_string(rest_index) : set.names[rest_index];
  p.record.rest_index = rest_index;
  p.record.vertices = set.vertex_count();
  p.record.proxy_vertices = p.proxy.is_identity() ? 0 : p.proxy.vertex_count();
  p.record.shapes = set.size();
  p.record.fingerprint = fingerprint(set);
  p.record.parts = p.full_ties.parts;
  p.record.ties = static_cast<int>(p.full_ties.edges.rows());
  p.record.rigid_parts = static_cast<int>(p.rigid.size());
  reporter.message("computing ACAP features of the " + role + " set (" + std::to_string(set.size()) + " shapes, " +
                   std::to_string(p.proxy.vertex_count()) + (p.proxy.is_identity() ? " vertices)" : "-vertex proxy)"));
  AcapOptions acap;
  acap.ties = p.ties;
  const AcapExtractor extractor(p.rest, p.F, acap);
  p.features = extractor.features(shapes, threads);
  fit_scaling(p.features, p.record);

  return p;
}

void seed_set_draws(const std::string& role, unsigned long seed) {
  torch::manual_seed(seed * 7919 + (role == "source" ? 11 : 13));
}

std::vector<int64_t> random_held_out(const PreparedSet& p, double share) {
  const int n = p.record.shapes;
  int n_val = static_cast<int>(std::floor(share * n));
  if (n - n_val < 2) n_val = 0;
  const torch::Tensor perm = torch::randperm(n);
  std::vector<int64_t> val(perm.data_ptr<int64_t>(), perm.data_ptr<int64_t>() + n_val);
  std::sort(val.begin(), val.end());
  return val;
}

void hold_out(PreparedSet& p, const std::vector<int64_t>& held, const AugmentConfig& augment, StageReporter& reporter) {
  const int n = p.record.shapes;
  std::vector<int64_t> train;
  for (int64_t i = 0; i < n; ++i)
    if (!std::binary_search(held.begin(), held.end(), i)) train.push_back(i);
  const int min_shapes = augment.min_shapes;
  if (n < min_shapes && train.size() >= 2) {
    const torch::Tensor xs = scale_features(p.features, p.record);
    const torch::Tensor flat = xs.index_select(0, torch::tensor(train)).reshape({static_cast<int64_t>(train.size()), -1});
    torch::Tensor d = torch::cdist(flat.unsqueeze(0), flat.unsqueeze(0)).squeeze(0);
    d.fill_diagonal_(INFINITY);
    const torch::Tensor nearest = d.argmin(1);
    const int want = min_shapes - n;
    const int per = (want + static_cast<int>(train.size()) - 1) / static_cast<int>(train.size());
    const torch::Tensor order = torch::randperm(static_cast<int64_t>(train.size()));
    int added = 0;
    for (int k = 1; k <= per && added < want; ++k) {
      const double w = static_cast<double>(k) / (per + 1);
      for (int64_t r = 0; r < order.size(0) && added < want; ++r) {
        const int64_t a = order[r].item<int64_t>(), b = nearest[a].item<int64_t>();
        p.features.push_back((1.0 - w) * p.features[train[a]] + w * p.features[train[b]]);
        train.push_back(static_cast<int64_t>(p.features.size()) - 1);
        ++added;
      }
    }
    p.record.augmented = added;
    reporter.message("the " + p.role + " set has " + std::to_string(n) + " shapes (< " + std::to_string(min_shapes) +
                     "): added " + std::to_string(added) +
                     " blends of shapes with their nearest neighbour in feature space");
  }
  p.x = scale_features(p.features, p.record);
  p.train_idx = torch::tensor(train, torch::kLong);
  p.val_idx = torch::tensor(held, torch::kLong);
}

void write_part_files(const std::filesystem::path& dir, const PreparedSet& p) {
  write_ties(dir / (p.role + "_ties.npy"), p.full_ties.edges);
  if (!p.proxy.is_identity()) write_ties(dir / (p.role + "_proxy_ties.npy"), p.ties);
  write_rigid_parts(dir / (p.role + "_rigid.npy"), p.rigid);
}

}  // namespace autodt::vcgan
