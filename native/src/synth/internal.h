// Pieces shared by the synthetic pair generators (not part of the public API).
#pragma once

#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "autodt/mesh/mesh.h"
#include "autodt/synth/synthetic.h"

namespace autodt::synth::detail {

// SplitMix64: tiny, well mixed, and identical on every platform (std distributions are not).
class Rng {
public:
  explicit Rng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1).
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Standard normal (Box-Muller).
  double normal() {
    const double u = 1.0 - uniform();
    return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * M_PI * uniform());
  }

private:
  std::uint64_t state_;
};

// An independent stream for one purpose ("source_train", "test", ...), so that adding shapes to
// one set does not change the others.
Rng stream(std::uint64_t seed, const std::string& purpose);

// Scalar field on R^3, negative inside.
using ImplicitFunction = std::function<double(const Eigen::Vector3d&)>;

// Polygonises the zero level set of `f` inside [lo, hi] on a grid of spacing `h` by surface nets
// (one vertex per cell the surface crosses, projected onto the surface; one quad, split along its
// shorter diagonal, per crossed grid edge), outward-facing. Retries with shifted grids until the
// result is one closed, manifold, positively oriented surface; throws autodt::Error naming `what`
// when none is.
Mesh polygonise(const ImplicitFunction& f, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double h,
                const std::string& what);

// Empty when V, F is one closed, edge- and vertex-manifold, outward-oriented surface without
// degenerate faces; otherwise what is wrong.
std::string closed_manifold_problem(const MatrixX3d& V, const MatrixX3i& F);

// Signed volume enclosed by the mesh (positive for outward-facing triangles).
double signed_volume(const MatrixX3d& V, const MatrixX3i& F);

}  // namespace autodt::synth::detail
