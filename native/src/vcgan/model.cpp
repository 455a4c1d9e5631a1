#include "autodt/vcgan/model.h"

#include <algorithm>
#include <chrono>
#include <mutex>

#include "autodt/acap/acap.h"
#include "autodt/core/error.h"
#include "autodt/core/threads.h"
#include "autodt/direct/surface_map.h"
#include "autodt/mesh/part_ties.h"
#include "autodt/mesh/rigid_parts.h"
#include "autodt/proxy/proxy.h"
#include "vcgan/allocator.h"
#include "vcgan/features.h"
#include "vcgan/model_files.h"
#include "vcgan/networks.h"
#include "vcgan/training_lock.h"
#include "vcgan/transfer_methods.h"

namespace fs = std::filesystem;

namespace autodt {

namespace {

AcapOptions acap_options(const TieEdges& ties) {
  AcapOptions options;
  options.ties = ties;
  return options;
}

AcapReconstructorOptions reconstructor_options(const TieEdges& ties) {
  AcapReconstructorOptions options;
  options.ties = ties;
  return options;
}

}  // namespace

struct TransferModel::Impl {
  fs::path dir;
  vcgan::Manifest manifest;
  ModelInfo info;
  Mesh source_rest, target_rest;  // full resolution
  // The proxies the networks work on (identity proxies for a model trained without them).
  Proxy source_proxy, target_proxy;
  // The ties between parts the model was trained with (model_files.h; none before format 9): of the
  // full rest meshes and of the proxies.
  TieEdges source_ties, target_ties, source_proxy_ties, target_proxy_ties;
  // The rigid pieces of each full rest mesh (model_files.h; none before format 10 or with parts.rigid
  // 0), put back as rigid bodies after each reconstruction of that side.
  RigidPartCarrier source_rigid, target_rigid;
  vcgan::Vae vae_s{nullptr}, vae_t{nullptr};
  vcgan::Generator G{nullptr};
  vcgan::RetrievalTable retrieval;  // empty for a model without one
  std::unique_ptr<vcgan::FeatureTransfer> networks, retrieve;  // when the model has them
  mutable std::unique_ptr<vcgan::DirectFeatureTransfer> direct;  // made with its map, once
  mutable std::once_flag direct_once;
  mutable std::unique_ptr<vcgan::ExampleFeatureTransfer> examples;  // fitted on first use, once
  mutable std::once_flag examples_once;
  mutable std::unique_ptr<vcgan::BlendedFeatureTransfer> blend;  // weighed on first use, once
  mutable std::once_flag blend_once;
  std::unique_ptr<AcapExtractor> extractor;          // of the source proxy
  // Of the source proxy with each part's own one-rings, direct transfer's (direct.source_ties 0);
  // null where it would be `extractor` (a mesh of one part, or direct.source_ties 1).
  std::unique_ptr<AcapExtractor> own_rings_extractor;
  // The extractor the method reads its source features with.
  const AcapExtractor& extractor_for(TransferMethod m) const {
    if (m == TransferMethod::chosen) m = info.transfer_method;
    return m == TransferMethod::direct && own_rings_extractor ? *own_rings_extractor : *extractor;
  }
  std::unique_ptr<AcapReconstructor> reconstructor;  // of the full target mesh
  // Per target proxy vertex, its source proxy vertex (direct transfer): read with the model since
  // format 5; for older models made on the first direct transfer (it depends only on the rest meshes;
  // a model that transfers through the networks never pays for it), unaligned as they were trained.
  mutable std::once_flag direct_map_once;
  mutable Eigen::VectorXi direct_map;
  const Eigen::VectorXi& map_for_direct() const {
    std::call_once(direct_map_once, [&] {
      if (direct_map.size() > 0) return;
      SurfaceMapOptions options;
      options.alignment_rounds = manifest.config.direct.align_rounds;
      direct_map = map_rest_surfaces(proxy_shape(target_proxy, target_rest.V), target_proxy.F,
                                     proxy_shape(source_proxy, source_rest.V), source_proxy.F, options);
    });
    return direct_map;
  }
  // The method's feature transfer; throws naming what the model lacks.
  const vcgan::FeatureTransfer& method(TransferMethod m) const {
    if (m == TransferMethod::chosen) m = info.transfer_method;
    switch (m) {
      case TransferMethod::direct: {
        std::call_once(direct_once, [&] { direct = std::make_unique<vcgan::DirectFeatureTransfer>(map_for_direct()); });
        return *direct;
      }
      case TransferMethod::blend:
        require_networks("transfer --method blend");
        require_retrieval(m);
        std::call_once(blend_once, [&] {
          blend = std::make_unique<vcgan::BlendedFeatureTransfer>(method(TransferMethod::direct), *networks, retrieval,
                                                                  map_for_direct(), proxy_shape(target_proxy, target_rest.V));
        });
        return *blend;
      case TransferMethod::retrieval:
      case TransferMethod::examples:
        require_retrieval(m);
        if (m == TransferMethod::retrieval) return *retrieve;
        std::call_once(examples_once,
                       [&] {
                         examples = std::make_unique<vcgan::ExampleFeatureTransfer>(
                             retrieval, map_for_direct(), proxy_shape(target_proxy, target_rest.V));
                       });
        return *examples;
      default:
        require_networks("transfer --method vcgan");
        return *networks;
    }
  }
  // Throws when the model has no retrieval table, naming the method that needs it.
  void require_retrieval(TransferMethod m) const {
    if (retrieve) return;
    throw Error("model " + dir.string() + " has no retrieval table (trained before model format 8, or with "
                "direct.max_rank and choice.validation 0): transfer --method " + transfer_method_name(m) + " needs one");
  }
  // Throws when the model was trained without its networks (direct.networks 0), naming what needed them.
  void require_networks(const std::string& what) const {
    if (G) return;
    throw Error("model " + dir.string() + " has no networks (" + what + " needs them): its transfer goes direct, so "
                "training left them out (direct.networks 0); add them with autodt train ... --model " + dir.string() +
                " --resume --set direct.networks=1");
  }
};

const char* transfer_method_name(TransferMethod method) {
  switch (method) {
    case TransferMethod::chosen: return "chosen";
    case TransferMethod::vcgan: return "vcgan";
    case TransferMethod::direct: return "direct";
    case TransferMethod::retrieval: return "retrieval";
    case TransferMethod::examples: return "examples";
    case TransferMethod::blend: return "blend";
  }
  return "chosen";
}

TransferMethod parse_transfer_method(const std::string& name) {
  for (TransferMethod m : {TransferMethod::chosen, TransferMethod::vcgan, TransferMethod::direct, TransferMethod::retrieval,
                           TransferMethod::examples, TransferMethod::blend})
    if (name == transfer_method_name(m)) return m;
  throw UsageError("unknown transfer method '" + name + "' (choose chosen, vcgan, direct, retrieval, examples or blend)");
}

ModelInfo read_model_info(const fs::path& model_dir) {
  vcgan::remove_stale_training_lock(model_dir);  // a training killed with kill -9 left it
  const vcgan::Manifest m = vcgan::read_manifest(model_dir);
  ModelInfo info;
  info.format_version = m.format_version;
  info.source_vertices = m.source.vertices;
  info.target_vertices = m.target.vertices;
  info.finished_stages = m.finished;
  info.transfer_method = parse_transfer_method(m.transfer_method);
  info.candidate_errors = m.candidate_errors;
  info.candidate_agreement = m.candidate_agreement;
  info.choice_by_agreement = m.choice_by_agreement;
  info.choice_refines = m.choice_refines;
  info.validation_pairs = static_cast<int>(m.validation_pairs.size());
  info.direct_fits = m.direct_fits;
  info.has_networks = m.has("vae_source") && m.has("vae_target") && m.has("cyclegan");
  info.direct_median_rank = m.direct_median_rank;
  info.direct_top1 = m.direct_top1;
  info.source_parts = m.source.parts;
  info.source_ties = m.source.ties;
  info.source_rigid_parts = m.source.rigid_parts;
  info.target_parts = m.target.parts;
  info.target_ties = m.target.ties;
  info.target_rigid_parts = m.target.rigid_parts;
  return info;
}

TransferModel::TransferModel() : impl_(std::make_unique<Impl>()) {}
TransferModel::~TransferModel() = default;
TransferModel::TransferModel(TransferModel&&) noexcept = default;
TransferModel& TransferModel::operator=(TransferModel&&) noexcept = default;

TransferModel TransferModel::load(const fs::path& model_dir) {
  using namespace vcgan;
  install_caching_allocator();
  TransferModel model;
  Impl& p = *model.impl_;
  p.dir = model_dir;
  remove_stale_training_lock(model_dir);  // a training killed with kill -9 left it
  p.manifest = read_manifest(model_dir);
  const Manifest& m = p.manifest;
  const bool networks = m.has("vae_source") && m.has("vae_target") && m.has("cyclegan");
  // A model that direct transfer fits is trained without its networks when direct.networks is 0.
  if (!has_transfer_stages(m)) {
    for (const char* stage : {"vae_source", "vae_target", "cyclegan"}) {
      if (!m.has(stage)) {
        throw Error("model " + model_dir.string() + " has not finished stage '" + stage +
                    "' (finish it with autodt train --resume)");
      }
    }
  }
  // A weight file damaged or changed since training would give other transfers without a word.
  verify_model_files(model_dir, m);
  p.info = read_model_info(model_dir);
  p.source_rest = read_mesh(model_dir / "source_rest.obj");
  p.target_rest = read_mesh(model_dir / "target_rest.obj");
  if (p.source_rest.V.rows() != m.source.vertices || p.target_rest.V.rows() != m.target.vertices) {
    throw Error("model " + model_dir.string() + ": the rest meshes do not match the manifest's vertex counts");
  }
  const int64_t latent = m.config.vae.latent;
  const auto load_proxy = [&](const std::string& role, const SetRecord& record, const Mesh& full) {
    if (record.proxy_vertices == 0) return identity_proxy(static_cast<int>(full.V.rows()), full.F);
    Proxy proxy = read_proxy_files(model_dir, role, record.vertices);
    if (proxy.vertex_count() != record.proxy_vertices)
      throw Error("model " + model_dir.string() + ": the " + role + " proxy has " + std::to_string(proxy.vertex_count()) +
                  " vertices, the manifest says " + std::to_string(record.proxy_vertices));
    return proxy;
  };
  p.source_proxy = load_proxy("source", m.source, p.source_rest);
  p.target_proxy = load_proxy("target", m.target, p.target_rest);
  if (m.format_version >= 9) {
    const auto load_ties = [&](const std::string& role, const Proxy& proxy, TieEdges& full, TieEdges& on_proxy) {
      full = read_ties(model_dir / (role + "_ties.npy"), proxy.full_vertices);
      on_proxy = proxy.is_identity() ? full : read_ties(model_dir / (role + "_proxy_ties.npy"), proxy.vertex_count());
    };
    load_ties("source", p.source_proxy, p.source_ties, p.source_proxy_ties);
    load_ties("target", p.target_proxy, p.target_ties, p.target_proxy_ties);
  }
  if (m.format_version >= 10) {
    const auto load_rigid = [&](const std::string& role, const Mesh& rest) {
      const Eigen::VectorXi part = mesh_parts(rest.F, static_cast<int>(rest.V.rows()));
      const std::vector<int> rigid = read_rigid_parts(model_dir / (role + "_rigid.npy"), part.maxCoeff() + 1);
      return RigidPartCarrier(rest.V, part, rigid);
    };
    p.source_rigid = load_rigid("source", p.source_rest);
    p.target_rigid = load_rigid("target", p.target_rest);
  }
  if (networks) {
    auto mean_s = std::make_shared<NeighbourMean>(
        NeighbourMean::from_faces(p.source_proxy.F, p.source_proxy.vertex_count(), p.source_proxy_ties));
    auto mean_t = std::make_shared<NeighbourMean>(
        NeighbourMean::from_faces(p.target_proxy.F, p.target_proxy.vertex_count(), p.target_proxy_ties));
    p.vae_s = Vae(mean_s, latent);
    p.vae_t = Vae(mean_t, latent);
    p.G = Generator(latent, m.config.gan.residual);
    load_module(p.vae_s.ptr(), model_dir / "vae_source.pt");
    load_module(p.vae_t.ptr(), model_dir / "vae_target.pt");
    load_module(p.G.ptr(), model_dir / "G.pt");
    p.vae_s->eval();
    p.vae_t->eval();
    p.G->eval();
    p.networks = std::make_unique<NetworkFeatureTransfer>(p.vae_s, p.G, p.vae_t, m.source, m.target);
  }
  if (m.format_version >= 8) {
    p.retrieval = read_retrieval_table(model_dir, p.source_proxy.vertex_count(), p.target_proxy.vertex_count());
    if (!p.retrieval.source.empty()) p.retrieve = std::make_unique<RetrievalFeatureTransfer>(p.retrieval);
  }
  if (m.format_version >= 5)
    p.direct_map = read_direct_map(model_dir, p.target_proxy.vertex_count(), p.source_proxy.vertex_count());
  p.extractor = std::make_unique<AcapExtractor>(proxy_shape(p.source_proxy, p.source_rest.V), p.source_proxy.F,
                                                acap_options(p.source_proxy_ties));
  if (!m.config.direct.source_ties && p.source_proxy_ties.rows() > 0)
    p.own_rings_extractor = std::make_unique<AcapExtractor>(proxy_shape(p.source_proxy, p.source_rest.V),
                                                            p.source_proxy.F, acap_options(TieEdges()));
  p.reconstructor = std::make_unique<AcapReconstructor>(p.target_rest.V, p.target_rest.F,
                                                        reconstructor_options(p.target_ties));
  return model;
}

const ModelInfo& TransferModel::info() const { return impl_->info; }
const MatrixX3d& TransferModel::source_rest() const { return impl_->source_rest.V; }
const MatrixX3i& TransferModel::source_faces() const { return impl_->source_rest.F; }
const MatrixX3d& TransferModel::target_rest() const { return impl_->target_rest.V; }
const MatrixX3i& TransferModel::target_faces() const { return impl_->target_rest.F; }

std::vector<MatrixX3d> TransferModel::transfer(const std::vector<MatrixX3d>& frames, const TransferOptions& options) const {
  using namespace vcgan;
  const Impl& p = *impl_;
  for (size_t k = 0; k < frames.size(); ++k) {
    if (frames[k].rows() != p.source_rest.V.rows()) {
      throw Error("transfer: frame " + std::to_string(k) + " has " + std::to_string(frames[k].rows()) +
                  " vertices, but the model's source mesh has " + std::to_string(p.source_rest.V.rows()));
    }
  }
  if (frames.empty()) return {};
  const int threads = resolve_thread_count(options.threads);
  torch::set_num_threads(threads);
  const FeatureTransfer& method = p.method(options.method);
  const AcapExtractor& extractor = p.extractor_for(options.method);
  const Eigen::RowVector3d c_s0 = centroid(p.source_rest.V), c_t0 = centroid(p.target_rest.V);
  const double ratio = rest_size(p.target_rest.V) / rest_size(p.source_rest.V);
  const auto place = [&](const MatrixX3d& frame) -> Eigen::RowVector3d {
    return options.root_motion ? Eigen::RowVector3d(c_t0 + ratio * (centroid(frame) - c_s0)) : c_t0;
  };
  std::vector<MatrixX3d> out(frames.size());
  // The frames go through in pieces, each piece's ACAP features continuing the rotation choices of
  // the piece before: the buffers of one piece are freed and reused by the next, so a long animation
  // touches little fresh memory (first touches of memory, page faults, cost more than the arithmetic
  // here), and the networks still see batches.
  constexpr size_t kPiece = 16;
  const auto started = std::chrono::steady_clock::now();
  AcapFeatures last;
  for (size_t begin = 0; begin < frames.size(); begin += kPiece) {
    if (options.cancel) options.cancel->throw_if_cancelled();
    const size_t end = std::min(frames.size(), begin + kPiece);
    std::vector<MatrixX3d> piece;
    for (size_t k = begin; k < end; ++k) piece.push_back(proxy_shape(p.source_proxy, frames[k]));
    std::vector<AcapFeatures> features = extractor.features(piece, threads, {}, nullptr, begin > 0 ? &last : nullptr);
    last = features.back();
    const std::vector<AcapFeatures> mapped = method.map(features);
    features.clear();
    at::parallel_for(0, static_cast<int64_t>(end - begin), 1, [&](int64_t b, int64_t e) {
      for (int64_t k = b; k < e; ++k) {
        const Eigen::RowVector3d c = place(frames[begin + static_cast<size_t>(k)]);
        MatrixX3d& shape = out[begin + static_cast<size_t>(k)];
        shape = reconstruct_full(p.target_proxy, *p.reconstructor, mapped[static_cast<size_t>(k)], &c);
        if (options.rigid_parts) p.target_rigid.carry(shape);
      }
    });
    if (options.progress) {
      ProgressEvent event;
      event.stage = "transfer";
      event.iteration = static_cast<long>(end);
      event.total = static_cast<long>(frames.size());
      event.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      event.eta_s = event.elapsed_s / static_cast<double>(end) * static_cast<double>(frames.size() - end);
      options.progress(event);
    }
  }
  return out;
}

std::vector<MatrixX3d> TransferModel::autoencode(const std::vector<MatrixX3d>& shapes, ModelSide side,
                                                 int threads) const {
  using namespace vcgan;
  const Impl& p = *impl_;
  const bool target = side == ModelSide::target;
  const Mesh& rest = target ? p.target_rest : p.source_rest;
  // The VAE works on the side's proxy (the full mesh itself for a model trained without one), as in
  // transfer: shapes go onto the proxy, the decoded features back to the full mesh.
  const Proxy& proxy = target ? p.target_proxy : p.source_proxy;
  const SetRecord& record = target ? p.manifest.target : p.manifest.source;
  p.require_networks("autoencode");
  Vae& vae = const_cast<Vae&>(target ? p.vae_t : p.vae_s);
  const char* name = target ? "target" : "source";
  for (size_t k = 0; k < shapes.size(); ++k) {
    if (shapes[k].rows() != rest.V.rows()) {
      throw Error(std::string("autoencode: shape ") + std::to_string(k) + " has " + std::to_string(shapes[k].rows()) +
                  " vertices, but the model's " + name + " mesh has " + std::to_string(rest.V.rows()));
    }
  }
  if (shapes.empty()) return {};
  threads = threads > 0 ? threads : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  torch::set_num_threads(threads);
  torch::NoGradGuard guard;
  // The transfer keeps these for the source side only; the other side's are made for this call.
  std::unique_ptr<AcapExtractor> own_extractor;
  const AcapExtractor* extractor = p.extractor.get();
  if (target) {
    own_extractor = std::make_unique<AcapExtractor>(proxy_shape(proxy, rest.V), proxy.F, acap_options(p.target_proxy_ties));
    extractor = own_extractor.get();
  }
  std::unique_ptr<AcapReconstructor> own_reconstructor;
  const AcapReconstructor* reconstructor = p.reconstructor.get();
  if (!target) {
    own_reconstructor = std::make_unique<AcapReconstructor>(rest.V, rest.F, reconstructor_options(p.source_ties));
    reconstructor = own_reconstructor.get();
  }
  const int64_t v = proxy.vertex_count();
  std::vector<MatrixX3d> out(shapes.size());
  constexpr size_t kPiece = 16;  // as in transfer: bounded memory, batches for the networks
  AcapFeatures last;
  for (size_t begin = 0; begin < shapes.size(); begin += kPiece) {
    const size_t end = std::min(shapes.size(), begin + kPiece);
    std::vector<MatrixX3d> piece;
    for (size_t k = begin; k < end; ++k) piece.push_back(proxy_shape(proxy, shapes[k]));
    const std::vector<AcapFeatures> features = extractor->features(piece, threads, {}, nullptr, begin > 0 ? &last : nullptr);
    last = features.back();
    const torch::Tensor decoded = vae->decode(vae->encode_mean(scale_features(features, record))).contiguous();
    const float* x = decoded.data_ptr<float>();
    at::parallel_for(0, static_cast<int64_t>(end - begin), 1, [&](int64_t b, int64_t e) {
      AcapFeatures f;
      for (int64_t k = b; k < e; ++k) {
        const size_t i = begin + static_cast<size_t>(k);
        const Eigen::RowVector3d c = centroid(shapes[i]);
        unscale_shape(x + k * v * 9, v, record, f);
        out[i] = reconstruct_full(proxy, *reconstructor, f, &c);
        (target ? p.target_rigid : p.source_rigid).carry(out[i]);
      }
    });
  }
  return out;
}

}  // namespace autodt
