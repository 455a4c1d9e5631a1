// What ACAP extraction and reconstruction share about the rest shape: edges, guarded cotangent
// weights, one-rings and connected components; and a small parallel loop.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "autodt/acap/acap.h"

namespace autodt::acap_detail {

struct Topology {
  int vertex_count = 0;
  AcapEdgeWeights edges;
  // One-rings in compressed rows: the neighbours of i are neighbour[ring_begin[i] .. ring_begin[i+1]),
  // ring_edge[k] the row of that edge in edges.
  std::vector<int> ring_begin, neighbour, ring_edge;
  // component[i] the connected component of vertex i (unreferenced vertices are components of their
  // own); seed[c] its lowest-numbered vertex, where propagation starts and which reconstruction pins.
  std::vector<int> component, seed;

  int degree(int i) const { return ring_begin[i + 1] - ring_begin[i]; }
};

// Throws autodt::Error when F refers to vertices outside rest or rest has non-finite coordinates.
Topology build_topology(const MatrixX3d& rest, const MatrixX3i& F);

// Area-weighted vertex normals, each scaled to `scale` times the mean length of the vertex's one-ring
// edges in V (zero for a vertex without faces).
MatrixX3d scaled_normals(const Topology& topo, const MatrixX3d& V, const MatrixX3i& F, double scale);

// Runs fn(i) for i in [0, n) on `threads` threads (0: all cores). The first exception thrown by any
// call is rethrown after every thread has stopped. Before each call `cancel` is polled (throws
// autodt::Cancelled); after each, `progress` gets {stage, finished count, n, elapsed}, serialised.
void parallel_for(int n, int threads, const std::function<void(int)>& fn, const std::string& stage = {},
                  const ProgressCallback& progress = {}, const CancelToken* cancel = nullptr);

}  // namespace autodt::acap_detail
