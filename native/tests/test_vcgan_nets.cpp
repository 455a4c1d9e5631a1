// The VC-GAN building blocks: the mesh-convolution operator against a dense reference, shapes and
// gradients of every network, and that the VAE and SimNet can fit small problems.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "autodt/core/error.h"
#include "test_data.h"
#include "vcgan/adam.h"
#include "vcgan/distances.h"
#include "vcgan/mesh_conv.h"
#include "vcgan/mesh_conv_kernels.h"
#include "vcgan/networks.h"
#include "vcgan/stages.h"
#include "vcgan/transfer_methods.h"

namespace autodt::vcgan {
namespace {

// Dense one-ring mean of a mesh, built independently of the CSR code.
torch::Tensor dense_mean(const MatrixX3i& F, int64_t V) {
  torch::Tensor adj = torch::zeros({V, V});
  auto a = adj.accessor<float, 2>();
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      a[F(f, k)][F(f, (k + 1) % 3)] = 1;
      a[F(f, (k + 1) % 3)][F(f, k)] = 1;
    }
  }
  return adj / adj.sum(1, true);
}

std::shared_ptr<const NeighbourMean> sphere_mean(int levels, MatrixX3i* F_out = nullptr) {
  const Mesh m = test::icosphere(levels);
  if (F_out) *F_out = m.F;
  return std::make_shared<NeighbourMean>(NeighbourMean::from_faces(m.F, m.V.rows()));
}

TEST(VcganMeshConv, NeighbourMeanMatchesDenseReferenceWithGradients) {
  torch::manual_seed(1);
  MatrixX3i F;
  auto op = sphere_mean(2, &F);
  const int64_t V = op->vertices;
  const torch::Tensor A = dense_mean(F, V);
  const torch::Tensor x = torch::randn({3, V, 5}, torch::requires_grad());
  const torch::Tensor w = torch::randn({3, V, 5});
  const torch::Tensor y = op->apply(x);
  const torch::Tensor y_ref = torch::matmul(A, x.detach());
  EXPECT_LT((y - y_ref).abs().max().item<float>(), 1e-5);
  (y * w).sum().backward();
  const torch::Tensor g_ref = torch::matmul(A.t(), w);
  EXPECT_LT((x.grad() - g_ref).abs().max().item<float>(), 1e-5);
  // An unbatched [V, C] input gives the same rows.
  EXPECT_LT((op->apply(x.detach()[1]) - y_ref[1]).abs().max().item<float>(), 1e-5);
}

TEST(VcganMeshConv, ResultDoesNotDependOnThreadCount) {
  torch::manual_seed(2);
  auto op = sphere_mean(3);
  const torch::Tensor x = torch::randn({4, op->vertices, 9});
  torch::set_num_threads(1);
  const torch::Tensor y1 = op->apply(x);
  torch::set_num_threads(2);
  const torch::Tensor y2 = op->apply(x);
  EXPECT_TRUE(torch::equal(y1, y2));
}

TEST(VcganMeshConv, LayerIsEquationTwoAndItsMirror) {
  torch::manual_seed(3);
  MatrixX3i F;
  auto op = sphere_mean(1, &F);
  const torch::Tensor A = dense_mean(F, op->vertices);
  MeshConv conv(op, 4, 6, true);
  const torch::Tensor x = torch::randn({2, op->vertices, 4});
  const torch::Tensor ref =
      torch::matmul(x, conv->w_point.t()) + torch::matmul(torch::matmul(A, x), conv->w_neighbour.t()) + conv->bias;
  EXPECT_LT((conv->forward(x) - ref).abs().max().item<float>(), 1e-5);
  const torch::Tensor y = torch::randn({2, op->vertices, 6});
  const torch::Tensor ref_t =
      torch::matmul(y, conv->w_point) + torch::matmul(torch::matmul(A, y), conv->w_neighbour) + conv->bias_transposed;
  EXPECT_LT((conv->transposed(y) - ref_t).abs().max().item<float>(), 1e-5);
}

// The fused 9 -> 9 kernel (the networks' layers) against the dense formula, values and every gradient,
// for the layer and its mirror.
TEST(VcganMeshConv, FusedNineChannelLayerMatchesDenseReferenceWithGradients) {
  torch::manual_seed(8);
  MatrixX3i F;
  auto op = sphere_mean(2, &F);
  const torch::Tensor A = dense_mean(F, op->vertices);
  MeshConv conv(op, 9, 9, true);
  {
    torch::NoGradGuard guard;
    conv->bias.uniform_(-1, 1);
    conv->bias_transposed.uniform_(-1, 1);
  }
  for (bool mirror : {false, true}) {
    const torch::Tensor x = torch::randn({3, op->vertices, 9}, torch::requires_grad());
    const torch::Tensor w = torch::randn({3, op->vertices, 9});
    const torch::Tensor P = mirror ? conv->w_point.t() : conv->w_point, N = mirror ? conv->w_neighbour.t() : conv->w_neighbour;
    const torch::Tensor& b = mirror ? conv->bias_transposed : conv->bias;
    const torch::Tensor y = mirror ? conv->transposed(x) : conv->forward(x);
    const auto grads = torch::autograd::grad({(y * w).sum()}, {x, conv->w_point, conv->w_neighbour, b});
    const torch::Tensor ref = torch::matmul(x, P.t()) + torch::matmul(torch::matmul(A, x), N.t()) + b;
    const auto ref_grads = torch::autograd::grad({(ref * w).sum()}, {x, conv->w_point, conv->w_neighbour, b});
    EXPECT_LT((y - ref).abs().max().item<float>(), 1e-4) << mirror;
    for (size_t k = 0; k < grads.size(); ++k) {
      const float scale = 1.0f + ref_grads[k].abs().max().item<float>();
      EXPECT_LT((grads[k] - ref_grads[k]).abs().max().item<float>() / scale, 1e-4) << mirror << " gradient " << k;
    }
  }
  // Weight gradients are summed in a fixed order: the same for any thread count.
  const torch::Tensor x = torch::randn({4, op->vertices, 9});
  std::vector<torch::Tensor> per_threads;
  for (int t : {1, 2}) {
    torch::set_num_threads(t);
    per_threads.push_back(torch::autograd::grad({conv->forward(x).pow(2).sum()}, {conv->w_neighbour})[0]);
  }
  EXPECT_TRUE(torch::equal(per_threads[0], per_threads[1]));
}

// The kernel skips what autograd does not ask for (the input gradient of a data batch, the weight
// gradients of a frozen layer): what it does compute must not change.
TEST(VcganMeshConv, FusedLayerGivesTheSameGradientsWhenOnlySomeAreWanted) {
  torch::manual_seed(9);
  auto op = sphere_mean(2);
  MeshConv conv(op, 9, 9, true);
  const torch::Tensor x0 = torch::randn({3, op->vertices, 9});
  const torch::Tensor w = torch::randn({3, op->vertices, 9});
  for (bool mirror : {false, true}) {
    auto run = [&](const torch::Tensor& x) { return ((mirror ? conv->transposed(x) : conv->forward(x)) * w).sum(); };
    const torch::Tensor x = x0.clone().requires_grad_(true);
    const auto all = torch::autograd::grad({run(x)}, {x, conv->w_point, conv->w_neighbour});
    const auto weights_only = torch::autograd::grad({run(x0)}, {conv->w_point, conv->w_neighbour});
    EXPECT_TRUE(torch::equal(all[1], weights_only[0])) << mirror;
    EXPECT_TRUE(torch::equal(all[2], weights_only[1])) << mirror;
    for (auto& p : conv->parameters()) p.requires_grad_(false);
    const auto input_only = torch::autograd::grad({run(x)}, {x});
    for (auto& p : conv->parameters()) p.requires_grad_(true);
    EXPECT_TRUE(torch::equal(all[0], input_only[0])) << mirror;
  }
}

// The `level` kernels (checked against the dense reference above where they are the CPU's best) and
// the portable ones give the same values and gradients up to rounding, for the layer and its mirror,
// and the same neighbour mean of 9 channels.
void expect_kernels_agree_with_portable(kernels::KernelLevel level) {
  torch::manual_seed(11);
  auto op = sphere_mean(3);
  MeshConv conv(op, 9, 9, true);
  {
    torch::NoGradGuard guard;
    conv->bias.uniform_(-1, 1);
    conv->bias_transposed.uniform_(-1, 1);
  }
  const torch::Tensor x0 = torch::randn({5, op->vertices, 9});
  const torch::Tensor w = torch::randn({5, op->vertices, 9});
  const kernels::KernelLevel was = kernels::use_kernels(level);
  for (bool mirror : {false, true}) {
    std::vector<std::vector<torch::Tensor>> results;
    for (kernels::KernelLevel run : {level, kernels::KernelLevel::portable}) {
      kernels::use_kernels(run);
      const torch::Tensor x = x0.clone().requires_grad_(true);
      const torch::Tensor y = mirror ? conv->transposed(x) : conv->forward(x);
      auto grads = torch::autograd::grad({(y * w).sum()}, {x, conv->w_point, conv->w_neighbour,
                                                           mirror ? conv->bias_transposed : conv->bias});
      grads.insert(grads.begin(), y.detach());
      results.push_back(grads);
    }
    for (size_t k = 0; k < results[0].size(); ++k) {
      const float scale = 1.0f + results[1][k].abs().max().item<float>();
      EXPECT_LT((results[0][k] - results[1][k]).abs().max().item<float>() / scale, 1e-5) << mirror << " output " << k;
    }
  }
  kernels::use_kernels(level);
  const torch::Tensor mean = op->apply(x0);
  kernels::use_kernels(kernels::KernelLevel::portable);
  EXPECT_LT((mean - op->apply(x0)).abs().max().item<float>(), 1e-5);
  kernels::use_kernels(was);
}

TEST(VcganMeshConv, Avx512AndPortableKernelsAgree) {
  if (kernels::best_kernels() < kernels::KernelLevel::avx512) GTEST_SKIP() << "this CPU has no AVX-512";
  expect_kernels_agree_with_portable(kernels::KernelLevel::avx512);
}

TEST(VcganMeshConv, Avx2AndPortableKernelsAgree) {
  if (kernels::best_kernels() < kernels::KernelLevel::avx2) GTEST_SKIP() << "this CPU has no AVX2 and FMA";
  expect_kernels_agree_with_portable(kernels::KernelLevel::avx2);
}

TEST(VcganMeshConv, FacesOutsideTheVertexRangeAreAnError) {
  MatrixX3i F(1, 3);
  F << 0, 1, 5;
  EXPECT_THROW(NeighbourMean::from_faces(F, 3), Error);
}

// Backpropagates `loss` and checks that every parameter of `m` got a finite, non-zero gradient.
void expect_gradients(torch::nn::Module& m, const torch::Tensor& loss) {
  for (auto& p : m.parameters()) {
    if (p.grad().defined()) p.mutable_grad().zero_();
  }
  loss.backward();
  for (const auto& item : m.named_parameters()) {
    ASSERT_TRUE(item.value().grad().defined()) << item.key();
    EXPECT_TRUE(torch::isfinite(item.value().grad()).all().item<bool>()) << item.key();
    EXPECT_GT(item.value().grad().abs().sum().item<float>(), 0.0f) << item.key();
  }
}

TEST(VcganNetworks, ShapesAndGradientsOfEveryModule) {
  torch::manual_seed(4);
  auto op = sphere_mean(2);
  const int64_t V = op->vertices, B = 5, L = 16;
  const torch::Tensor x = torch::rand({B, V, 9}) * 1.8 - 0.9;

  Vae vae(op, L);
  const auto enc = vae->encode(x);
  EXPECT_EQ(enc.mean.sizes(), torch::IntArrayRef({B, L}));
  EXPECT_EQ(enc.logvar.sizes(), torch::IntArrayRef({B, L}));
  const torch::Tensor z = enc.mean + torch::exp(0.5 * enc.logvar) * torch::randn({B, L});
  const torch::Tensor xr = vae->decode(z);
  EXPECT_EQ(xr.sizes(), x.sizes());
  EXPECT_LE(xr.abs().max().item<float>(), 1.0f);
  expect_gradients(*vae, (xr - x).pow(2).sum() + enc.logvar.exp().sum());

  SimNet sim(L);
  const torch::Tensor zs = torch::randn({B, L}), zt = torch::randn({B, L});
  EXPECT_EQ(sim->forward(zs, zt).sizes(), torch::IntArrayRef({B}));
  expect_gradients(*sim, sim->forward(zs, zt).pow(2).sum());

  SemanticSim sem(L, 8);
  EXPECT_EQ(sem->forward(zs, zt).sizes(), torch::IntArrayRef({B}));
  expect_gradients(*sem, sem->forward(zs, zt).sum());

  for (bool residual : {true, false}) {
    Generator g(L, residual);
    const torch::Tensor out = g->forward(zs);
    EXPECT_EQ(out.sizes(), zs.sizes());
    expect_gradients(*g, out.pow(2).sum());
  }

  Discriminator d(op);
  EXPECT_EQ(d->forward(x).sizes(), torch::IntArrayRef({B}));
  expect_gradients(*d, d->forward(x).pow(2).sum());
}

// FusedAdam against torch's Adam (its weight decay is the gradient 2 c p of the L2 term c |p|^2),
// including a step in which one parameter gets no gradient after having had one.
TEST(VcganAdam, MatchesTorchAdamWithTheL2TermAsWeightDecay) {
  torch::manual_seed(10);
  const double c = 0.05;
  std::vector<torch::Tensor> mine, ref;
  for (int64_t n : {7, 100000}) {
    const torch::Tensor p = torch::randn({n});
    mine.push_back(p.clone().requires_grad_(true));
    ref.push_back(p.clone().requires_grad_(true));
  }
  FusedAdam adam(mine, 1e-2, {c, c});
  torch::optim::Adam torch_adam(ref, torch::optim::AdamOptions(1e-2).weight_decay(2 * c));
  const torch::Tensor target = torch::randn({100000});
  for (int it = 0; it < 6; ++it) {
    adam.zero_grad();
    torch_adam.zero_grad();
    const bool both = it != 3;
    auto loss = [&](const std::vector<torch::Tensor>& q) {
      torch::Tensor l = (q[1] - target).pow(2).sum();
      return both ? l + q[0].pow(3).sum() : l;
    };
    loss(mine).backward();
    loss(ref).backward();
    adam.step();
    torch_adam.step();
  }
  for (size_t k = 0; k < mine.size(); ++k)
    EXPECT_LT((mine[k] - ref[k]).abs().max().item<float>(), 1e-5) << "parameter " << k;
}

// A hub: target 0 is close to every source, so raw retrieval picks it for all of them; the true
// partner of source i is target i + 1, closer than the others by a margin smaller than the hub's lead.
TEST(VcganRetrieval, HubnessCorrectionRecoversPartnersAHubHides) {
  const int64_t n = 5;
  torch::Tensor d = torch::full({n, n + 1}, 10.0);
  for (int64_t i = 0; i < n; ++i) {
    d[i][0] = 6.0;
    d[i][i + 1] = 8.0;
  }
  EXPECT_TRUE(d.argmin(1).eq(0).all().item<bool>());
  const torch::Tensor c = hubness_corrected(d, 1.0);
  ASSERT_EQ(c.sizes(), d.sizes());
  EXPECT_TRUE(c.argmin(1).equal(torch::arange(1, n + 1)));
  EXPECT_NEAR(c.sum(0).abs().max().item<double>(), 0.0, 1e-5);  // every column centred
  EXPECT_NEAR(c.sum(1).abs().max().item<double>(), 0.0, 1e-5);  // every row centred
  EXPECT_TRUE(hubness_corrected(d, 0.0).equal(d));
  // Source i's round trip through the hub comes back to source 0, through its partner to itself.
  const torch::Tensor zs = torch::eye(n), zt = torch::eye(n + 1);
  EXPECT_GT(round_trip_error(d, zs, zt), 0.5);
  EXPECT_LT(round_trip_error(c, zs, zt), 0.5);
  EXPECT_DOUBLE_EQ(choose_hubness(d, zs, zt, {0.0, 0.5, 1.0}), 1.0);
}

// Where the raw distances already pair every shape with its partner, the correction is not chosen.
TEST(VcganRetrieval, HubnessIsNotChosenWhereRetrievalAlreadyComesBack) {
  const int64_t n = 3;
  // Partners on the diagonal; shape 0 of each set is central (the middle of the pose space, near
  // everything), so its small row and column means make a full correction push it away.
  const torch::Tensor d = torch::tensor({{1.0, 2.0, 2.0}, {2.0, 1.5, 6.0}, {2.0, 6.0, 1.5}});
  const torch::Tensor zs = torch::eye(n), zt = torch::eye(n);
  EXPECT_DOUBLE_EQ(round_trip_error(d, zs, zt), 0.0);
  EXPECT_FALSE(hubness_corrected(d, 1.0).argmin(1).equal(torch::arange(n)));
  EXPECT_DOUBLE_EQ(choose_hubness(d, zs, zt, {0.0, 0.5, 1.0}), 0.0);
}

TEST(VcganRetrieval, AnchorIsTheMeanCodeOfTheKNearest) {
  const torch::Tensor d = torch::tensor({{3.0, 1.0, 2.0, 9.0}, {0.5, 7.0, 8.0, 0.1}}, torch::kFloat);
  const torch::Tensor codes = torch::tensor({{1.0, 0.0}, {0.0, 1.0}, {2.0, 2.0}, {4.0, -4.0}}, torch::kFloat);
  const torch::Tensor a2 = retrieval_anchors(d, codes, 2);
  EXPECT_TRUE(a2.allclose(torch::tensor({{1.0, 1.5}, {2.5, -2.0}})));
  const torch::Tensor a1 = retrieval_anchors(d, codes, 1);
  EXPECT_TRUE(a1.allclose(torch::tensor({{0.0, 1.0}, {4.0, -4.0}})));
  // k beyond the set is all of it.
  EXPECT_TRUE(retrieval_anchors(d, codes, 99).allclose(codes.mean(0, true).expand({2, 2})));
}

TEST(VcganNetworks, VaeDrivesReconstructionLossDownByALargeFactor) {
  torch::manual_seed(5);
  torch::set_num_threads(2);
  const Mesh sphere = test::icosphere(2);
  auto op = std::make_shared<NeighbourMean>(NeighbourMean::from_faces(sphere.F, sphere.V.rows()));
  // Eight smooth feature fields: each channel a different low-order function of position.
  const int64_t V = op->vertices, N = 8;
  torch::Tensor P = torch::empty({V, 3});
  for (int64_t i = 0; i < V; ++i)
    for (int k = 0; k < 3; ++k) P[i][k] = sphere.V(i, k);
  const torch::Tensor coef = torch::rand({N, 3, 9}) * 2 - 1;
  const torch::Tensor x = 0.8 * torch::tanh(torch::einsum("vk,nkc->nvc", {P, coef}));
  Vae vae(op, 16);
  const std::vector<torch::Tensor> params = vae->parameters();
  FusedAdam adam(params, 1e-3, std::vector<double>(params.size(), 0.0));
  auto recon = [&] { return (vae->decode(vae->encode(x).mean) - x).pow(2).sum(2).sum(1).mean(); };
  const float first = recon().item<float>();
  for (int it = 0; it < 400; ++it) {
    adam.zero_grad();
    const auto e = vae->encode(x);
    const torch::Tensor z = e.mean + torch::exp(0.5 * e.logvar) * torch::randn_like(e.mean);
    const torch::Tensor kl = -0.5 * (1 + e.logvar - e.mean.pow(2) - e.logvar.exp()).sum(1).mean();
    const torch::Tensor loss = (vae->decode(z) - x).pow(2).sum(2).sum(1).mean() + 0.01 * kl;
    loss.backward();
    adam.step();
  }
  const float last = recon().item<float>();
  EXPECT_LT(last, first / 20) << "first " << first << " last " << last;
  std::printf("VAE reconstruction %.4f -> %.4f\n", first, last);
}

TEST(VcganNetworks, SimNetFitsASyntheticDistance) {
  torch::manual_seed(6);
  torch::set_num_threads(2);
  const int64_t L = 8;
  const torch::Tensor Ms = torch::randn({L, 4}), Mt = torch::randn({L, 4});
  auto distance = [&](const torch::Tensor& zs, const torch::Tensor& zt) {
    return 0.3 * (torch::matmul(zs, Ms) - torch::matmul(zt, Mt)).norm(2, 1) + 0.05;
  };
  SimNet sim(L);
  FusedAdam adam(sim->parameters(), 1e-3);
  for (int it = 0; it < 200; ++it) {
    const torch::Tensor zs = torch::randn({64, L}), zt = torch::randn({64, L});
    adam.zero_grad();
    (sim->forward(zs, zt) - distance(zs, zt)).abs().mean().backward();
    adam.step();
  }
  const torch::Tensor zs = torch::randn({512, L}), zt = torch::randn({512, L});
  const torch::Tensor d = distance(zs, zt);
  const float rel = ((sim->forward(zs, zt) - d).abs() / d).mean().item<float>();
  EXPECT_LT(rel, 0.15) << "mean relative error on unseen pairs";
  std::printf("SimNet relative error %.4f\n", rel);
}

// The examples' transfer (direct transfer corrected by the fitted pairs), on features of 300
// vertices with the identity as direct transfer's map and a rest of two clusters far apart (two
// regions of 150 vertices).
struct ExampleTable {
  static constexpr int kVertices = 300;
  RetrievalTable table;
  Eigen::VectorXi identity = Eigen::VectorXi::LinSpaced(kVertices, 0, kVertices - 1);
  MatrixX3d rest = MatrixX3d::Random(kVertices, 3);
  ExampleTable() { rest.bottomRows(kVertices / 2).col(0).array() += 10; }
  static AcapFeatures random_shape(unsigned seed) {
    std::srand(seed);
    return AcapFeatures::Random(kVertices, 9);
  }
};

// Poses of three parameters (as a gait's phase and amplitude are): every shape a blend of three
// basis deformations.
struct ThreeParameterPoses {
  AcapFeatures basis[3] = {ExampleTable::random_shape(1), ExampleTable::random_shape(2), ExampleTable::random_shape(3)};
  ThreeParameterPoses() { std::srand(4); }
  AcapFeatures next() {
    const Eigen::Vector3d a = Eigen::Vector3d::Random();
    return a[0] * basis[0] + a[1] * basis[1] + a[2] * basis[2];
  }
};

TEST(ExampleTransfer, CorrectionsThatFollowTheSourceAreLearnedAndTheRestStaysDirect) {
  ExampleTable t;
  ThreeParameterPoses poses;
  // Each partner holds twice what direct transfer makes of its source shape: the correction is D(s).
  for (unsigned k = 0; k < 12; ++k) {
    t.table.source.push_back(poses.next());
    t.table.target.push_back(2 * t.table.source.back());
  }
  const ExampleFeatureTransfer examples(t.table, t.identity, t.rest);
  EXPECT_EQ(examples.corrected_share(), 1.0);
  const AcapFeatures frame = poses.next();  // a new pose of the same parameters
  const AcapFeatures out = examples.map({frame}).front();
  EXPECT_LT((out - 2 * frame).norm(), 0.05 * (2 * frame).norm());
  // The rest (no deformation) stays the rest.
  EXPECT_EQ(examples.map({AcapFeatures::Zero(ExampleTable::kVertices, 9)}).front(),
            AcapFeatures::Zero(ExampleTable::kVertices, 9));
}

TEST(ExampleTransfer, ARegionWhoseCorrectionsOweNothingToTheSourceStaysDirect) {
  ExampleTable t;
  ThreeParameterPoses poses;
  // The first cluster's partners hold twice the source's deformation, the second's the source's
  // plus noise (as a partner's mismatch with its source shape would be).
  for (unsigned k = 0; k < 12; ++k) {
    const AcapFeatures s = poses.next();
    AcapFeatures partner = s + ExampleTable::random_shape(100 + k);
    partner.topRows(ExampleTable::kVertices / 2) = 2 * s.topRows(ExampleTable::kVertices / 2);
    t.table.source.push_back(s);
    t.table.target.push_back(partner);
  }
  const ExampleFeatureTransfer examples(t.table, t.identity, t.rest);
  EXPECT_EQ(examples.corrected_share(), 0.5);
  const AcapFeatures frame = poses.next();
  const AcapFeatures out = examples.map({frame}).front();
  const int half = ExampleTable::kVertices / 2;
  EXPECT_EQ(out.bottomRows(half), frame.bottomRows(half));  // direct transfer itself
  EXPECT_LT((out.topRows(half) - 2 * frame.topRows(half)).norm(), 0.05 * (2 * frame.topRows(half)).norm());
  EXPECT_THROW(ExampleFeatureTransfer(RetrievalTable{}, t.identity, t.rest), Error);
  EXPECT_THROW(ExampleFeatureTransfer(t.table, t.identity, t.rest.topRows(10)), Error);
}

}  // namespace
}  // namespace autodt::vcgan
