// One training set as the networks see it (private to autodt_vcgan): its proxy (autodt/proxy/proxy.h;
// the set's own mesh when that is small enough), the rest shape, ACAP features
// of every shape scaled for the networks, the VAE's training / validation split and the blends that
// small sets are augmented with (our addition; augment.min_shapes).
#pragma once

#include <torch/torch.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "autodt/acap/acap.h"
#include "autodt/mesh/part_ties.h"
#include "autodt/mesh/rigid_parts.h"
#include "autodt/mesh/shape_set.h"
#include "autodt/proxy/proxy.h"
#include "autodt/vcgan/config.h"
#include "vcgan/model_files.h"
#include "vcgan/networks.h"
#include "vcgan/stage_reporter.h"

namespace autodt::vcgan {

struct PreparedSet {
  std::string role;  // "source" / "target"
  MatrixX3d full_rest;  // the set's own rest mesh (rounded as rest)
  MatrixX3i full_F;
  Proxy proxy;          // of full_rest: what the networks see
  MatrixX3d rest;       // the proxy's rest shape (full_rest itself without a proxy)
  MatrixX3i F;          // the proxy's faces
  // The parts of full_rest and their ties (autodt/mesh/part_ties.h, default options, less those that
  // stretch in the set's shapes: parts.tie_stretch), and the ties of the proxy's rest (computed on it
  // and thinned by the shapes carried to it; full_ties.edges without a proxy). Every ACAP stage of
  // training uses these, and the model folder keeps them for every transfer.
  PartTies full_ties;
  TieEdges ties;
  // The rigid pieces of full_rest (autodt/mesh/rigid_parts.h; part numbers of full_ties.part), decided
  // from it and the set's shapes by parts.rigid_vertices and parts.rigid_bend; none with parts.rigid 0.
  std::vector<int> rigid;
  // Per vertex of rest (the proxy's), its rigid group: parts that move as one rigid body in the set's
  // shapes (rigid_groups, parts.group_bend), which direct transfer's surface map pairs as one.
  Eigen::VectorXi groups;
  std::shared_ptr<const NeighbourMean> mean;
  SetRecord record;
  std::vector<AcapFeatures> features;  // the given shapes, then the blends
  torch::Tensor x;                     // all of them scaled, [N, #V, 9]
  torch::Tensor train_idx, val_idx;    // rows of x for VAE training / validation (held out)
};

// Prepares `set` with shape `rest_index` as the rest: its proxy (proxy.vertices; the reporter says when
// there is one), the ACAP features of every shape carried to it and their scaling, its rigid pieces
// (parts); no shape held out yet (hold_out). The reporter says how many parts a mesh of several has,
// how they are tied and how many of them are rigid.
// Throws autodt::Error for a set of fewer than 2 shapes, a rest shape that check_rest_shape or
// part_ties refuse (naming its file: a vertex of no face, a degenerate part), autodt::UsageError for a
// rest index outside the set, make_proxy's errors (a mesh the simplifier cannot hold);
// autodt::Cancelled through the reporter.
PreparedSet prepare_set(const std::string& role, const ShapeSet& set, int rest_index, const ProxyConfig& proxy,
                        const PartsConfig& parts, int threads, StageReporter& reporter);

// Seeds libtorch's generator for the held-out draw and the blends of one set (`role` "source" or
// "target"), so that both come out the same in a resumed run.
void seed_set_draws(const std::string& role, unsigned long seed);

// A `share` of the given shapes drawn at random (after seed_set_draws), none when fewer than 2 would
// be left: the VAE's early-stopping set of vae.validation. Sorted.
std::vector<int64_t> random_held_out(const PreparedSet& p, double share);

// Holds the given shapes `held` (rows of p.features, sorted, distinct) out of the VAE's training (they
// become its validation rows), then, when the set has fewer than augment.min_shapes shapes, adds blends
// of each remaining shape with its nearest neighbour in feature space (our addition), drawn with
// libtorch's generator as it stands; sets p.x, p.train_idx, p.val_idx and the record's augmentation.
void hold_out(PreparedSet& p, const std::vector<int64_t>& held, const AugmentConfig& augment, StageReporter& reporter);

// The files of a prepared set's parts in a model folder: ROLE_ties.npy (of the full mesh), with a
// proxy ROLE_proxy_ties.npy (autodt/mesh/part_ties.h write_ties), and ROLE_rigid.npy (its rigid
// pieces, autodt/mesh/rigid_parts.h write_rigid_parts); see model_files.h.
void write_part_files(const std::filesystem::path& dir, const PreparedSet& p);

}  // namespace autodt::vcgan
