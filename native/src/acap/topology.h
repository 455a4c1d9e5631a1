// What ACAP extraction and reconstruction share about the rest shape: edges, guarded cotangent
// weights, one-rings and connected components; and a small parallel loop.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "autodt/acap/acap.h"
#include "autodt/mesh/part_ties.h"

namespace autodt::acap_detail {

struct Topology {
  int vertex_count = 0;
  // The mesh's edges (rows 0 .. real_edges-1, as acap_edge_weights), then the ties between its parts
  // (autodt/mesh/part_ties.h), each weighted like the real edges around its two ends: their mean
  // weight, times (their mean length / the tie's length)^2 where the tie is longer, so that a long tie
  // weighs in the per-vertex fit and the reconstruction about as one real edge does.
  AcapEdgeWeights edges;
  int real_edges = 0;
  // One-rings in compressed rows: the neighbours of i are neighbour[ring_begin[i] .. ring_begin[i+1]),
  // ring_edge[k] the row of that edge in edges.
  std::vector<int> ring_begin, neighbour, ring_edge;
  // component[i] the connected component of vertex i (unreferenced vertices are components of their
  // own); seed[c] its lowest-numbered vertex, where propagation starts and which reconstruction pins.
  std::vector<int> component, seed;

  int degree(int i) const { return ring_begin[i + 1] - ring_begin[i]; }
};

// Throws autodt::Error when check_rest_shape refuses rest or a tie is not a pair of its vertices
// (check_ties). ties null or empty: the mesh's edges alone.
Topology build_topology(const MatrixX3d& rest, const MatrixX3i& F, const TieEdges* ties = nullptr);

// The ties an ACAP stage uses: `given` when set, otherwise part_ties(rest, F, options).edges.
TieEdges resolve_ties(const MatrixX3d& rest, const MatrixX3i& F, const std::optional<TieEdges>& given,
                      const PartTieOptions& options);

// Area-weighted vertex normals, each scaled to `scale` times the mean length of the vertex's one-ring
// edges in V (its real edges: ties leave the normal edge as it was) (zero for a vertex without faces).
MatrixX3d scaled_normals(const Topology& topo, const MatrixX3d& V, const MatrixX3i& F, double scale);

// Runs fn(i) for i in [0, n) on `threads` threads (0: all cores). The first exception thrown by any
// call is rethrown after every thread has stopped. Before each call `cancel` is polled (throws
// autodt::Cancelled); after each, `progress` gets {stage, finished count, n, elapsed}, serialised.
void parallel_for(int n, int threads, const std::function<void(int)>& fn, const std::string& stage = {},
                  const ProgressCallback& progress = {}, const CancelToken* cancel = nullptr);

}  // namespace autodt::acap_detail
