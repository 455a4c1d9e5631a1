#include "vcgan/stages.h"

#include <algorithm>
#include <cmath>

#include "autodt/core/error.h"
#include "vcgan/adam.h"

namespace autodt::vcgan {
namespace {

constexpr int64_t kChunk = 64;

// Parameters with their L2 coefficients: `coefficient` for weight matrices, 0 for biases and
// batch-norm parameters.
FusedAdam make_adam(const torch::nn::Module& m, double lr, double coefficient) {
  std::vector<torch::Tensor> params;
  std::vector<double> l2;
  for (const auto& p : m.parameters()) {
    params.push_back(p);
    l2.push_back(p.dim() >= 2 ? coefficient : 0.0);
  }
  return FusedAdam(params, lr, l2);
}

std::vector<torch::Tensor> snapshot(const torch::nn::Module& m) {
  std::vector<torch::Tensor> out;
  for (const auto& p : m.parameters()) out.push_back(p.detach().clone());
  return out;
}

void restore(torch::nn::Module& m, const std::vector<torch::Tensor>& saved) {
  torch::NoGradGuard guard;
  auto params = m.parameters();
  for (size_t k = 0; k < params.size(); ++k) params[k].copy_(saved[k]);
}

torch::Tensor kl_divergence(const torch::Tensor& mean, const torch::Tensor& logvar) {
  return -0.5 * (1 + logvar - mean.pow(2) - logvar.exp()).sum(1).mean();
}

}  // namespace

VaeImpl::Encoded encode_all(Vae& vae, const torch::Tensor& x) {
  torch::NoGradGuard guard;
  std::vector<torch::Tensor> means, logvars;
  for (int64_t b = 0; b < x.size(0); b += kChunk) {
    const auto e = vae->encode(x.slice(0, b, std::min(b + kChunk, x.size(0))));
    means.push_back(e.mean);
    logvars.push_back(e.logvar);
  }
  if (means.empty()) return {torch::zeros({0, vae->latent()}), torch::zeros({0, vae->latent()})};
  return {torch::cat(means), torch::cat(logvars)};
}

torch::Tensor decode_all(Vae& vae, const torch::Tensor& z) {
  torch::NoGradGuard guard;
  std::vector<torch::Tensor> out;
  for (int64_t b = 0; b < z.size(0); b += kChunk) out.push_back(vae->decode(z.slice(0, b, std::min(b + kChunk, z.size(0)))));
  if (out.empty()) return torch::zeros({0, vae->vertices(), 9});
  return torch::cat(out);
}

double reconstruction_error(Vae& vae, const torch::Tensor& x) {
  if (x.size(0) == 0) return -1.0;
  const torch::Tensor r = decode_all(vae, encode_all(vae, x).mean);
  return (r - x).pow(2).sum({1, 2}).mean().item<double>();
}

VaeStageResult train_vae(Vae& vae, const torch::Tensor& x_train, const torch::Tensor& x_val, const VaeConfig& config,
                         StageReporter& reporter) {
  const long iterations = config.iterations;
  const long check_every = config.check_every;
  const long patience = config.patience;
  const int64_t n = x_train.size(0);
  const int64_t batch = std::min<int64_t>(n, config.batch);
  const double kl_weight = config.kl_weight;
  FusedAdam adam = make_adam(*vae, config.lr, config.l2_weight);
  const torch::Tensor& x_check = x_val.size(0) > 0 ? x_val : x_train;

  VaeStageResult result;
  double best = INFINITY;
  long since_best = 0;
  std::vector<torch::Tensor> best_weights;
  std::map<std::string, double> losses;
  for (long it = 1; it <= iterations; ++it) {
    const torch::Tensor x = batch < n ? x_train.index_select(0, torch::randperm(n).slice(0, 0, batch)) : x_train;
    adam.zero_grad();
    const auto e = vae->encode(x);
    const torch::Tensor z = e.mean + torch::exp(0.5 * e.logvar) * torch::randn_like(e.mean);
    const torch::Tensor recon = (vae->decode(z) - x).pow(2).sum({1, 2}).mean();
    const torch::Tensor kl = kl_divergence(e.mean, e.logvar);
    (recon + kl_weight * kl).backward();
    adam.step();
    result.iterations = it;
    losses["recon"] = recon.item<double>();
    losses["kl"] = kl.item<double>();
    if (it % check_every == 0 || it == iterations) {
      const double err = reconstruction_error(vae, x_check);
      losses[x_val.size(0) > 0 ? "val_recon" : "train_recon"] = err;
      if (err < best * (1.0 - 0.005)) {
        best = err;
        since_best = 0;
        result.best_iteration = it;
        best_weights = snapshot(*vae);
      } else if (patience > 0 && ++since_best >= patience) {
        reporter.step(it, iterations, losses, true);
        reporter.message("validation error stopped improving: stopped at iteration " + std::to_string(it) +
                         ", keeping iteration " + std::to_string(result.best_iteration));
        break;
      }
    }
    reporter.step(it, iterations, losses);
  }
  if (!best_weights.empty()) restore(*vae, best_weights);
  result.train_recon = reconstruction_error(vae, x_train);
  result.val_recon = reconstruction_error(vae, x_val);
  return result;
}

namespace {

// Splits the pairs (i, j) of an Ns x Nt grid into training and held-out index lists (flat i * Nt + j).
std::pair<torch::Tensor, torch::Tensor> split_pairs(int64_t ns, int64_t nt, double fraction) {
  const int64_t total = ns * nt;
  const torch::Tensor perm = torch::randperm(total);
  const int64_t held = std::min<int64_t>(total - 1, static_cast<int64_t>(std::floor(fraction * total)));
  return {perm.slice(0, held), perm.slice(0, 0, held)};
}

template <class Net>
SimStageResult fit_pairs(Net& sim, const torch::Tensor& zs, const torch::Tensor& zt, const torch::Tensor& d,
                         const torch::Tensor& train, const torch::Tensor& held, const SimNetConfig& config,
                         StageReporter& reporter, const torch::Tensor& relative_to, double unit) {
  const int64_t nt = zt.size(0);
  const torch::Tensor flat_d = d.reshape({-1});
  FusedAdam adam = make_adam(*sim, config.lr, config.l2_weight);
  const long it1 = config.iterations, it2 = config.iterations2;
  const long total = it1 + it2;
  SimStageResult result;
  std::map<std::string, double> losses;
  auto predict = [&](const torch::Tensor& idx) { return sim->forward(zs.index_select(0, idx.div(nt, "floor")), zt.index_select(0, idx.remainder(nt))); };
  // The figures are measured on at most kMostPairs of them, evenly spaced: all 4 million pairs of 2000
  // by 2000 shapes took minutes, silent and deaf to Ctrl-C, for two numbers of the log.
  auto rel_error = [&](const torch::Tensor& all) {
    if (all.numel() == 0) return -1.0;
    constexpr int64_t kMostPairs = 32768;
    const torch::Tensor idx = all.numel() > kMostPairs ? all.slice(0, 0, all.numel(), (all.numel() + kMostPairs - 1) / kMostPairs) : all;
    torch::NoGradGuard guard;
    // In chunks of pairs: all of a 500 x 500 set's pairs at once held SimNet's activations for 225,000
    // pairs (gigabytes, kept by the caching allocator for the rest of training).
    constexpr int64_t kPairs = 16384;
    double sum = 0;
    for (int64_t b = 0; b < idx.numel(); b += kPairs) {
      reporter.check_cancelled();
      const torch::Tensor part = idx.slice(0, b, std::min(b + kPairs, idx.numel()));
      const torch::Tensor err = (predict(part) - flat_d.index_select(0, part)).abs();
      sum += (relative_to.defined() ? err * unit / relative_to.reshape({-1}).index_select(0, part) : err)
                 .sum()
                 .item<double>();
    }
    return sum / static_cast<double>(idx.numel());
  };
  for (long it = 1; it <= total; ++it) {
    const bool first = it <= it1;
    if (it == it1 + 1) adam.set_lr(config.lr2);
    const int64_t batch = std::min<int64_t>(train.numel(), first ? config.batch : config.batch2);
    const torch::Tensor idx = train.index_select(0, torch::randint(train.numel(), {batch}, torch::kLong));
    adam.zero_grad();
    const torch::Tensor loss = (predict(idx) - flat_d.index_select(0, idx)).abs().mean();
    loss.backward();
    adam.step();
    result.iterations = it;
    result.loss = loss.item<double>();
    losses["l1"] = result.loss;
    reporter.step(it, total, losses);
  }
  result.train_rel_error = rel_error(train);
  result.val_rel_error = rel_error(held);
  return result;
}

}  // namespace

SimStageResult train_simnet(SimNet& sim, const torch::Tensor& zs, const torch::Tensor& zt, const torch::Tensor& d,
                            const torch::Tensor& raw, double raw_per_unit, const SimNetConfig& config,
                            StageReporter& reporter) {
  const auto [train, held] = split_pairs(zs.size(0), zt.size(0), config.validation);
  return fit_pairs(sim, zs, zt, d, train, held, config, reporter, raw, raw_per_unit);
}

SimStageResult train_semantic(SemanticSim& sim, const torch::Tensor& zs, const torch::Tensor& zt,
                              const std::vector<std::pair<int, int>>& pairs, double far, const SimNetConfig& config,
                              StageReporter& reporter) {
  const int64_t ns = zs.size(0), nt = zt.size(0);
  torch::Tensor d = torch::full({ns, nt}, far);
  for (auto [i, j] : pairs) d[i][j] = 0.0;
  // Every given pair is repeated so it weighs as much as the other pairs of its row and column.
  std::vector<int64_t> idx;
  for (int64_t k = 0; k < ns * nt; ++k) idx.push_back(k);
  const int64_t repeat = std::max<int64_t>(1, (ns + nt) / 2);
  for (auto [i, j] : pairs)
    for (int64_t r = 0; r < repeat; ++r) idx.push_back(i * nt + j);
  const torch::Tensor train = torch::tensor(idx, torch::kLong);
  return fit_pairs(sim, zs, zt, d, train, torch::zeros({0}, torch::kLong), config, reporter, torch::Tensor(), 1.0);
}

namespace {

// A latent batch: `z` [batch, latent], and for the posterior samples the rows of the shapes they
// were drawn around (`shape`, Long [batch - prior samples], the last rows of z).
struct LatentBatch {
  torch::Tensor z, shape;
};

LatentBatch sample_latent(const GanDomain& dom, int64_t batch, double prior_fraction) {
  const int64_t latent = dom.mean.size(1);
  const int64_t from_prior = static_cast<int64_t>(std::llround(prior_fraction * batch));
  LatentBatch b{torch::randn({batch, latent}), torch::zeros({0}, torch::kLong)};
  if (from_prior < batch) {
    const int64_t k = batch - from_prior;
    b.shape = torch::randint(dom.mean.size(0), {k}, torch::kLong);
    const torch::Tensor post = dom.mean.index_select(0, b.shape) +
                               torch::exp(0.5 * dom.logvar.index_select(0, b.shape)) * torch::randn({k, latent});
    b.z = torch::cat({b.z.slice(0, 0, from_prior), post});
  }
  return b;
}

// L_Retrieval of one direction: mapped [batch, latent] (the generator's images of `from`'s batch)
// against the anchors of the sampled shapes.
torch::Tensor retrieval_loss(const torch::Tensor& mapped, const LatentBatch& batch, const GanDomain& from) {
  const int64_t k = batch.shape.numel();
  if (k == 0 || !from.anchor.defined()) return torch::zeros({});
  return (mapped.slice(0, mapped.size(0) - k) - from.anchor.index_select(0, batch.shape)).abs().mean();
}

}  // namespace

std::map<std::string, double> train_cyclegan(Generator& G, Generator& F, Discriminator& Ds, Discriminator& Dt,
                                             GanDomain& source, GanDomain& target, const Similarity& sim,
                                             const CycleGanConfig& config, StageReporter& reporter) {
  const long iterations = config.iterations;
  const int64_t batch = config.batch;
  const double prior = config.prior_fraction;
  const double w_sim = config.sim_weight, w_cyc = config.cycle_weight, w_adv = config.adv_weight;
  const double w_ret = config.retrieval_weight;
  torch::nn::Module generators;
  generators.register_module("G", G.ptr());
  generators.register_module("F", F.ptr());
  torch::nn::Module discriminators;
  discriminators.register_module("Ds", Ds.ptr());
  discriminators.register_module("Dt", Dt.ptr());
  FusedAdam opt_g = make_adam(generators, config.lr, 0.0);
  FusedAdam opt_d = make_adam(discriminators, config.d_lr, 0.0);
  const std::vector<torch::Tensor> d_params = discriminators.parameters();
  for (auto* v : {&source.vae, &target.vae})
    for (auto& p : (*v)->parameters()) p.requires_grad_(false);
  G->train();
  F->train();
  std::map<std::string, double> losses;
  for (long it = 1; it <= iterations; ++it) {
    const LatentBatch bs = sample_latent(source, batch, prior), bt = sample_latent(target, batch, prior);
    const torch::Tensor &zs = bs.z, &zt = bt.z;
    // One forward pass of the fakes through the discriminators serves both players: the
    // discriminators' gradients of their fake terms are taken first (through D only), then the
    // generators' loss is backpropagated.
    opt_g.zero_grad();
    const torch::Tensor g_zs = G->forward(zs), f_zt = F->forward(zt);
    const torch::Tensor fake_t = target.vae->decode(g_zs), fake_s = source.vae->decode(f_zt);
    const torch::Tensor dt_fake = Dt->forward(fake_t), ds_fake = Ds->forward(fake_s);
    const torch::Tensor l_d_fake = dt_fake.pow(2).mean() + ds_fake.pow(2).mean();
    const auto d_fake_grads = torch::autograd::grad({l_d_fake}, d_params, {}, /*retain_graph=*/true);
    const torch::Tensor l_sim = sim(zs, g_zs).mean() + sim(f_zt, zt).mean();
    const torch::Tensor l_cyc = (F->forward(g_zs) - zs).abs().mean() + (G->forward(f_zt) - zt).abs().mean();
    const torch::Tensor l_adv = (dt_fake - 1).pow(2).mean() + (ds_fake - 1).pow(2).mean();
    torch::Tensor l_g = w_sim * l_sim + w_cyc * l_cyc + w_adv * l_adv;
    torch::Tensor l_ret = torch::zeros({});
    if (w_ret > 0) {
      l_ret = retrieval_loss(g_zs, bs, source) + retrieval_loss(f_zt, bt, target);
      l_g = l_g + w_ret * l_ret;
    }
    l_g.backward();
    opt_g.step();
    // Discriminators: real = the sets' VAE reconstructions.
    opt_d.zero_grad();
    const torch::Tensor rs = source.real.index_select(0, torch::randint(source.real.size(0), {batch}, torch::kLong));
    const torch::Tensor rt = target.real.index_select(0, torch::randint(target.real.size(0), {batch}, torch::kLong));
    const torch::Tensor l_d_real = (Dt->forward(rt) - 1).pow(2).mean() + (Ds->forward(rs) - 1).pow(2).mean();
    l_d_real.backward();
    {
      torch::NoGradGuard guard;
      for (size_t k = 0; k < d_params.size(); ++k) d_params[k].mutable_grad().add_(d_fake_grads[k]);
    }
    opt_d.step();
    const torch::Tensor l_d = l_d_real + l_d_fake;
    losses["sim"] = l_sim.item<double>();
    losses["cycle"] = l_cyc.item<double>();
    losses["adv"] = l_adv.item<double>();
    if (w_ret > 0) losses["retrieval"] = l_ret.item<double>();
    losses["disc"] = l_d.item<double>();
    reporter.step(it, iterations, losses);
  }
  G->eval();
  F->eval();
  return losses;
}

}  // namespace autodt::vcgan
