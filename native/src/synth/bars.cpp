// The "bars" pair: a round tube and a square bar on a chain of bones along x.
#include <algorithm>
#include <cmath>

#include "autodt/core/error.h"
#include "internal.h"

namespace autodt::synth {
namespace {

constexpr int kBarBones = 6;

// A closed sweep of `ring` (points (y, z), counter-clockwise) along x over `rings` cross-sections
// spanning [-length/2, length/2], the ring shrinking linearly by the fraction `taper` from the first to
// the last, each end closed by a fan around a centre pushed out by `dome`.
Mesh sweep(const std::vector<Eigen::Vector2d>& ring, int rings, double length, double dome, double taper) {
  const int n = static_cast<int>(ring.size());
  Mesh m;
  m.V.resize(static_cast<Eigen::Index>(n) * rings + 2, 3);
  for (int j = 0; j < rings; ++j) {
    const double x = -length / 2 + length * j / (rings - 1);
    const double scale = 1.0 - taper * j / (rings - 1);
    for (int k = 0; k < n; ++k) m.V.row(j * n + k) << x, scale * ring[k].x(), scale * ring[k].y();
  }
  const int c0 = n * rings, c1 = c0 + 1;
  m.V.row(c0) << -length / 2 - dome, 0, 0;
  m.V.row(c1) << length / 2 + dome, 0, 0;
  m.F.resize(2 * static_cast<Eigen::Index>(n) * (rings - 1) + 2 * n, 3);
  Eigen::Index f = 0;
  for (int j = 0; j + 1 < rings; ++j)
    for (int k = 0; k < n; ++k) {
      const int a = j * n + k, b = j * n + (k + 1) % n, c = (j + 1) * n + (k + 1) % n, d = (j + 1) * n + k;
      m.F.row(f++) << a, b, c;
      m.F.row(f++) << a, c, d;
    }
  for (int k = 0; k < n; ++k) {
    m.F.row(f++) << c0, (k + 1) % n, k;
    m.F.row(f++) << c1, (rings - 1) * n + k, (rings - 1) * n + (k + 1) % n;
  }
  return m;
}

// A chain of kBarBones equal bones along x; each vertex follows the bones by its position along the
// length, blended smoothly (smoothstep between neighbouring bone midpoints).
Character bar_character(std::string name, Mesh rest, double length) {
  Character c;
  c.name = std::move(name);
  c.rest = std::move(rest);
  for (int b = 0; b < kBarBones; ++b) {
    c.skeleton.names.push_back("segment" + std::to_string(b));
    c.skeleton.parent.push_back(b - 1);
    c.skeleton.head.emplace_back(-length / 2 + length * b / kBarBones, 0, 0);
    c.skeleton.tail.emplace_back(-length / 2 + length * (b + 1) / kBarBones, 0, 0);
  }
  c.weights = Eigen::MatrixXd::Zero(c.rest.V.rows(), kBarBones);
  for (Eigen::Index v = 0; v < c.rest.V.rows(); ++v) {
    const double s = std::clamp((c.rest.V(v, 0) + length / 2) / length, 0.0, 1.0) * kBarBones - 0.5;
    if (s <= 0) {
      c.weights(v, 0) = 1;
    } else if (s >= kBarBones - 1) {
      c.weights(v, kBarBones - 1) = 1;
    } else {
      const int b = static_cast<int>(std::floor(s));
      const double t = s - b, smooth = t * t * (3 - 2 * t);
      c.weights(v, b) = 1 - smooth;
      c.weights(v, b + 1) = smooth;
    }
  }
  return c;
}

Pose rest_pose() {
  Pose p;
  p.rotations.assign(kBarBones, Eigen::Vector3d::Zero());
  p.label = "rest";
  return p;
}

// A swimming motion: an upward (one-sided) bend wave about z travels along the chain, at a random
// phase of the cycle and a random amplitude, with a small twist riding on it and a small random
// perturbation of every joint. The poses of an animation lie on such a low-dimensional family;
// independent random angles per joint (generator version 2) filled a 15-dimensional space so
// sparsely that even the true nearest training pose was hardly nearer than the rest pose.
Pose swim_bar_pose(detail::Rng& rng) {
  Pose p = rest_pose();
  p.label = "swim";
  const double phase = rng.uniform(0.0, 2 * M_PI), amplitude = rng.uniform(0.15, 0.45);
  p.params = {{"phase", phase / (2 * M_PI)}, {"amplitude", amplitude}};
  for (int b = 1; b < kBarBones; ++b) {
    const double wave = std::sin(phase - 1.1 * b);
    const Eigen::Vector3d noise(rng.uniform(-0.03, 0.03), rng.uniform(-0.03, 0.03), rng.uniform(-0.03, 0.03));
    p.rotations[b] = Eigen::Vector3d(0.25 * amplitude * std::cos(phase - 1.1 * b), 0.0, amplitude * 0.5 * (1.0 + wave)) + noise;
  }
  return p;
}

}  // namespace

SyntheticPair make_bars_pair(const PairOptions& options) {
  SyntheticPair pair;
  pair.name = "bars";
  pair.seed = options.seed;
  pair.density = options.density;

  // Density d multiplies both the vertices around and along by sqrt(d) (exactly the defaults at 1).
  const double per_axis = std::sqrt(options.density);
  const auto scaled = [per_axis](int n) { return std::max(3, static_cast<int>(std::lround(n * per_axis))); };
  const int tube_sides = scaled(20), tube_rings = scaled(40) + 1;
  const double tube_length = 2.0, tube_radius = 0.16;
  std::vector<Eigen::Vector2d> circle;
  for (int k = 0; k < tube_sides; ++k) {
    const double a = 2 * M_PI * k / tube_sides;
    circle.emplace_back(tube_radius * std::cos(a), tube_radius * std::sin(a));
  }
  pair.source = bar_character("round tube", sweep(circle, tube_rings, tube_length, 0.5 * tube_radius, 0.5), tube_length);

  // Counter-clockwise around the square, `per_side` segments per side, starting at a corner.
  const int per_side = scaled(6), bar_rings = scaled(30) + 1;
  const double bar_length = 1.5, half = 0.14;
  std::vector<Eigen::Vector2d> square;
  const Eigen::Vector2d corners[4] = {{half, -half}, {half, half}, {-half, half}, {-half, -half}};
  for (int side = 0; side < 4; ++side)
    for (int k = 0; k < per_side; ++k)
      square.push_back(corners[side] + (corners[(side + 1) % 4] - corners[side]) * k / per_side);
  pair.target = bar_character("square bar", sweep(square, bar_rings, bar_length, 0.3 * half, 0.5), bar_length);

  detail::Rng source_rng = detail::stream(options.seed, "bars/source_train");
  detail::Rng target_rng = detail::stream(options.seed, "bars/target_train");
  detail::Rng test_rng = detail::stream(options.seed, "bars/test");
  pair.source_train.push_back(rest_pose());
  pair.target_train.push_back(rest_pose());
  for (int i = 1; i < options.train; ++i) {
    pair.source_train.push_back(swim_bar_pose(source_rng));
    pair.target_train.push_back(swim_bar_pose(target_rng));
  }
  for (int i = 0; i < options.test; ++i) pair.test.push_back(swim_bar_pose(test_rng));
  return pair;
}

}  // namespace autodt::synth
