// Mesh -> ACAP features -> mesh, measured: how well a set survives the round trip, and how fast.
#pragma once

#include <vector>

#include "autodt/acap/acap.h"

namespace autodt {

// Errors are vertex distances between each shape and its reconstruction (placed at the shape's own
// centroid, since features do not carry translation), divided by the rest shape's bounding-box
// diagonal.
struct AcapRoundTrip {
  int shapes = 0;
  int vertices = 0;
  std::vector<double> shape_mean_error, shape_max_error;  // per shape
  double mean_error = 0.0;                                // over all vertices of all shapes
  double max_error = 0.0;
  // Wall-clock milliseconds per shape with the given thread count (throughput, not latency).
  double ms_features_per_shape = 0.0;
  double ms_reconstruct_per_shape = 0.0;
  // Process CPU milliseconds per shape (all threads): what a shape costs, less sensitive than the
  // wall clock to other load on a shared machine.
  double cpu_ms_features_per_shape = 0.0;
  double cpu_ms_reconstruct_per_shape = 0.0;
  double ms_setup = 0.0;          // building the extractor (rest one-rings, weights)
  double ms_factorization = 0.0;  // factorising the rest Laplacian
};

// shapes  N arrays of #V by 3, F  #F by 3, rest  #V by 3. `threads` 0 means all cores.
// Throws what AcapExtractor and AcapReconstructor throw.
AcapRoundTrip acap_round_trip(const std::vector<MatrixX3d>& shapes, const MatrixX3i& F, const MatrixX3d& rest,
                              int threads = 0, const AcapOptions& options = {});

}  // namespace autodt
