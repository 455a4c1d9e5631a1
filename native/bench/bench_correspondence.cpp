// bench_correspondence: how well each cross-character signal finds the true pose (driver of
// scripts/bench-correspondence.sh; scoring only, so it may read the ground truth).
//
//   bench_correspondence NAME SOURCE_SET TARGET_SET (--synthetic synthetic.json | --by-index)
//                        [--cache DIR] [--threads N]
//
// The true partner of source training shape i: with --by-index the target shape of the same index;
// with --synthetic the target training shape whose joint rotations are nearest to i's (mean over
// bones of the angle of R_i^T R_j), since the synthetic pairs draw each side's poses independently.
// Per signal it prints one row: median rank of the true partner in i's row (0: it is the nearest),
// top-1 %, top-3 %, and for synthetic pairs the mean joint-angle distance of each row's nearest.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "autodt/acap/acap.h"
#include "autodt/direct/direct_match.h"
#include "autodt/direct/direct_transfer.h"
#include "autodt/eval/evaluate.h"
#include "autodt/lfd/lfd.h"
#include "autodt/match/correspondence.h"
#include "autodt/match/gromov_wasserstein.h"
#include "autodt/mesh/shape_set.h"
#include "autodt/vcgan/config.h"

namespace fs = std::filesystem;
using namespace autodt;

namespace {

using Rotations = std::vector<Eigen::Matrix3d>;

std::map<std::string, Rotations> read_poses(const nlohmann::json& list) {
  std::map<std::string, Rotations> out;
  for (const auto& p : list) {
    Rotations r;
    for (const auto& v : p["rotations"]) {
      const Eigen::Vector3d w(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
      const double a = w.norm();
      r.push_back(a > 0 ? Eigen::AngleAxisd(a, w / a).toRotationMatrix() : Eigen::Matrix3d::Identity());
    }
    out[p["file"].get<std::string>()] = r;
  }
  return out;
}

double joint_distance(const Rotations& a, const Rotations& b) {
  double sum = 0;
  for (std::size_t k = 0; k < a.size(); ++k) sum += Eigen::AngleAxisd(a[k].transpose() * b[k]).angle();
  return sum / a.size();
}

// Descriptors of a set, cached as .lfd files under `cache` (when given).
std::vector<LfdDescriptor> descriptors(const ShapeSet& set, const fs::path& cache, int threads) {
  if (!cache.empty() && fs::exists(cache / (std::to_string(set.size() - 1) + ".lfd"))) {
    std::vector<LfdDescriptor> d;
    for (int i = 0; i < set.size(); ++i) d.push_back(read_lfd_descriptor(cache / (std::to_string(i) + ".lfd")));
    return d;
  }
  const auto d = lfd_descriptors(set.shapes, set.F, threads);
  if (!cache.empty()) {
    fs::create_directories(cache);
    for (int i = 0; i < set.size(); ++i) write_lfd_descriptor(cache / (std::to_string(i) + ".lfd"), d[i]);
  }
  return d;
}

struct Truth {
  std::vector<int> partner;      // #S, the true target of each source shape
  Eigen::MatrixXd joint;         // #S by #T joint-angle distances (synthetic), else empty
};

void print_row(const std::string& pair, const std::string& signal, const Eigen::MatrixXd& d, const Truth& truth,
               const std::string& note = "") {
  const int S = d.rows();
  std::vector<double> ranks;
  int top1 = 0, top3 = 0;
  double joint = 0;
  for (int i = 0; i < S; ++i) {
    const double v = d(i, truth.partner[i]);
    int rank = 0;
    for (int j = 0; j < d.cols(); ++j) rank += d(i, j) < v;
    ranks.push_back(rank);
    top1 += rank == 0;
    top3 += rank < 3;
    Eigen::Index best;
    d.row(i).minCoeff(&best);
    if (truth.joint.size()) joint += truth.joint(i, best);
  }
  std::sort(ranks.begin(), ranks.end());
  const double median = S % 2 ? ranks[S / 2] : 0.5 * (ranks[S / 2 - 1] + ranks[S / 2]);
  std::printf("| %s | %s | %.1f | %.0f | %.0f | %s | %s |\n", pair.c_str(), signal.c_str(), median, 100.0 * top1 / S,
              100.0 * top3 / S, truth.joint.size() ? std::to_string(joint / S).substr(0, 5).c_str() : "-",
              note.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  try {
    if (argc < 5) {
      std::cerr << "usage: bench_correspondence NAME SOURCE_SET TARGET_SET (--synthetic FILE | --by-index) "
                   "[--cache DIR] [--threads N]\n";
      return 2;
    }
    const std::string name = argv[1];
    fs::path synthetic, cache;
    bool by_index = false;
    int threads = 0;
    for (int k = 4; k < argc; ++k) {
      const std::string a = argv[k];
      if (a == "--synthetic" && k + 1 < argc) synthetic = argv[++k];
      else if (a == "--by-index") by_index = true;
      else if (a == "--cache" && k + 1 < argc) cache = argv[++k];
      else if (a == "--threads" && k + 1 < argc) threads = std::stoi(argv[++k]);
      else throw std::runtime_error("unknown argument " + a);
    }
    const ShapeSet s = load_shape_set(argv[2]), t = load_shape_set(argv[3]);
    const fs::path pair_cache = cache.empty() ? fs::path() : cache / name;
    const auto ds = descriptors(s, pair_cache.empty() ? fs::path() : pair_cache / "source", threads);
    const auto dt = descriptors(t, pair_cache.empty() ? fs::path() : pair_cache / "target", threads);
    Eigen::MatrixXd lfd(s.size(), t.size());
    const auto d = lfd_distance_matrix(ds, dt, threads);
    for (int i = 0; i < s.size(); ++i)
      for (int j = 0; j < t.size(); ++j) lfd(i, j) = d[i][j];
    const Eigen::MatrixXd rel = relative_view_distances(ds, ds[0], dt, dt[0]);
    const AcapExtractor es(s.shapes[0], s.F), et(t.shapes[0], t.F);
    const auto fs_ = es.features(s.shapes, threads), ft = et.features(t.shapes, threads);

    Truth truth;
    if (by_index) {
      if (s.size() != t.size()) throw std::runtime_error("--by-index needs sets of one size");
      for (int i = 0; i < s.size(); ++i) truth.partner.push_back(i);
    } else {
      std::ifstream in(synthetic);
      const nlohmann::json j = nlohmann::json::parse(in);
      const auto ps = read_poses(j["poses"]["source_train"]), pt = read_poses(j["poses"]["target_train"]);
      truth.joint.resize(s.size(), t.size());
      for (int i = 0; i < s.size(); ++i)
        for (int k = 0; k < t.size(); ++k) truth.joint(i, k) = joint_distance(ps.at(s.names[i]), pt.at(t.names[k]));
      for (int i = 0; i < s.size(); ++i) {
        Eigen::Index best;
        truth.joint.row(i).minCoeff(&best);
        truth.partner.push_back(static_cast<int>(best));
      }
      std::printf("| %s | (best possible: the truth) | 0.0 | 100 | 100 | %.3f | |\n", name.c_str(),
                  truth.joint.rowwise().minCoeff().mean());
      std::printf("| %s | (random) | - | - | - | %.3f | |\n", name.c_str(), truth.joint.mean());
    }
    print_row(name, "raw LFD", lfd, truth);
    print_row(name, "LFD, double-centred (lambda 1)", autodt::hubness_corrected(lfd, 1.0), truth);
    print_row(name, "relative views, double-centred", autodt::hubness_corrected(rel, 1.0), truth);

    const Eigen::MatrixXd Cs = pose_distance_matrix(fs_), Ct = pose_distance_matrix(ft);
    const Eigen::MatrixXd cs = Cs / Cs.maxCoeff(), ct = Ct / Ct.maxCoeff();
    // One configuration of the fused coupling: GW alone, every candidate alpha, the choice.
    auto fused = [&](const std::string& config, const Eigen::MatrixXd& cross, double lambda, double eps,
                     bool linearised, int starts = CorrespondenceOptions{}.starts,
                     double tolerance = CorrespondenceOptions{}.tolerance) {
      CorrespondenceOptions o;
      o.hubness = lambda;
      o.tolerance = tolerance;
      o.epsilons = {eps};
      o.starts = starts;
      CorrespondenceOptions alone = o;
      alone.alphas = {0.0};
      const Correspondence gw = correspondence_from_distances(Cs, Ct, cross, alone);
      const Correspondence c = correspondence_from_distances(Cs, Ct, cross, o);
      char note[96];
      std::snprintf(note, sizeof note, "distortion %.5f", gw.candidates[0].score);
      print_row(name, config + ", alpha 0 (GW alone)", gw.distance, truth, note);
      const Eigen::MatrixXd h = autodt::hubness_corrected(cross, lambda);
      const Eigen::MatrixXd unit = (h.array() - h.minCoeff()) / (h.maxCoeff() - h.minCoeff());
      for (const auto& cand : c.candidates) {
        // Round trip through the coupling: a's partner's own best source, its within-set distance to a.
        double cycle = 0;
        for (int a = 0; a < s.size(); ++a) {
          Eigen::Index back;
          cand.distance.col(cand.partner[a]).minCoeff(&back);
          cycle += cs(a, back);
        }
        std::snprintf(note, sizeof note, "distortion %.5f cycle %.4f", cand.score, cycle / s.size());
        print_row(name, config + ", alpha " + std::to_string(cand.alpha).substr(0, 4), cand.distance, truth, note);
        if (!linearised) continue;
        // The linearised cost itself as the matrix: i's distance profile against j's under the
        // coupling, plus the cross term (-epsilon log P without the Sinkhorn potentials).
        const Eigen::ArrayXXd w = (-cand.distance.array() / eps).exp();
        const Eigen::MatrixXd P = (w / w.sum()).matrix();
        const Eigen::MatrixXd constC = (cs.cwiseProduct(cs).rowwise().mean()).replicate(1, t.size()) +
                                       (ct.cwiseProduct(ct).rowwise().mean()).transpose().replicate(s.size(), 1);
        const Eigen::MatrixXd residual = (1 - cand.alpha) * 2 * (constC - 2 * cs * P * ct) + cand.alpha * unit;
        print_row(name, config + ", alpha " + std::to_string(cand.alpha).substr(0, 4) + ", linearised cost as the matrix",
                  residual, truth);
      }
      if (std::getenv("BENCH_ALL")) {
        // Every candidate's matrix scaled to [0, 1] and averaged: no choice to get wrong.
        Eigen::MatrixXd mean = Eigen::MatrixXd::Zero(s.size(), t.size());
        for (const auto& cand : c.candidates)
          mean += (cand.distance.array() - cand.distance.minCoeff()).matrix() /
                  (cand.distance.maxCoeff() - cand.distance.minCoeff());
        print_row(name, config + ", every alpha averaged", mean, truth);
      }
      print_row(name, "**" + config + ", CHOSEN (alpha " + std::to_string(c.alpha).substr(0, 4) + ")**", c.distance,
                truth);
    };
    fused("fused GW, relative views", rel, 1.0, 0.02, false);
    // Direct transfer (autodt/direct): each source shape carried onto the target through the surface
    // map of the rest meshes, its rigid error against every target shape.
    const DirectTransfer direct(s.shapes[0], s.F, t.shapes[0], t.F);
    const Eigen::MatrixXd carried = direct_transfer_errors(direct, s.shapes, t.shapes, threads);
    print_row(name, "direct transfer (rigid error to each target shape)", carried, truth);
    fused("fused GW, direct transfer", carried, 0.0, 0.02, false);
    fused("fused GW, relative views + direct transfer", summed_cross_terms(rel, 1.0, carried, 0.0), 0.0, 0.02,
          false);
    // What autodt match and training use: the relative views, and where direct transfer fits or the
    // sum distorts the pose distances no more, the sum.
    const DirectCorrespondence product =
        correspond_with_direct(direct, s.shapes, t.shapes, DirectConfig{}.max_rank, threads);
    char fit[240];
    std::snprintf(fit, sizeof fit, "direct fit: median rank %.1f of %d; distortion %.5f (views) / %.5f (sum); so %s",
                  product.fit.median_rank, product.fit.target_shapes, product.views_distortion,
                  product.summed_distortion,
                  product.direct_term ? "relative views + direct transfer" : "relative views");
    print_row(name,
              "**autodt match (alpha " + std::to_string(product.correspondence.alpha).substr(0, 4) + ")**",
              product.correspondence.distance, truth, fit);
    // The variants measured while choosing the method (the record of what did not help).
    if (std::getenv("BENCH_ALL")) {
      fused("variant: fused GW, relative views, eps 0.01", rel, 1.0, 0.01, false);
      fused("variant: fused GW, relative views, lambda 0", rel, 0.0, 0.02, false);
      fused("variant: fused GW, relative views, 20 starts", rel, 1.0, 0.02, false, 20);
      fused("variant: fused GW, relative views, linearised", rel, 1.0, 0.02, true);
      auto unit = [](const Eigen::MatrixXd& m) {
        const Eigen::MatrixXd h = autodt::hubness_corrected(m, 1.0);
        return Eigen::MatrixXd((h.array() - h.minCoeff()) / (h.maxCoeff() - h.minCoeff()));
      };
      fused("variant: fused GW, LFD + relative views", unit(lfd) + unit(rel), 1.0, 0.02, false);
      fused("variant: fused GW, direct transfer, tolerance 0.1", carried, 0.0, 0.02, false, 5, 0.1);
      fused("variant: fused GW, relative views, tolerance 0.1", rel, 1.0, 0.02, false, 5, 0.1);
      fused("variant: fused GW, direct transfer, lambda 1", carried, 1.0, 0.02, false);
      for (double lambda : {1.0, 0.0})
        for (double eps : {0.02, 0.01, 0.005}) {
          char config[96];
          std::snprintf(config, sizeof config, "variant: fused GW, LFD lambda %.0f, eps %.3f", lambda, eps);
          fused(config, lfd, lambda, eps, lambda == 1.0 && eps == 0.02);
        }
    }
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "bench_correspondence: " << e.what() << "\n";
    return 1;
  }
}
