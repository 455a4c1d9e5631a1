// Carrying a proxy shape's ACAP features onto the full mesh, and rebuilding the full shape from them.
#include "autodt/core/error.h"
#include "autodt/proxy/proxy.h"

namespace autodt {

AcapFeatures full_features(const Proxy& proxy, const AcapFeatures& proxy_features) {
  if (proxy_features.rows() != proxy.vertex_count())
    throw Error("proxy: features have " + std::to_string(proxy_features.rows()) + " rows, the proxy " +
                std::to_string(proxy.vertex_count()) + " vertices");
  if (proxy.is_identity()) return proxy_features;
  AcapFeatures out(proxy.full_vertices, 9);
  for (int v = 0; v < proxy.full_vertices; ++v)
    out.row(v) = proxy.weights(v, 0) * proxy_features.row(proxy.corners(v, 0)) +
                 proxy.weights(v, 1) * proxy_features.row(proxy.corners(v, 1)) +
                 proxy.weights(v, 2) * proxy_features.row(proxy.corners(v, 2));
  return out;
}

MatrixX3d reconstruct_full(const Proxy& proxy, const AcapReconstructor& full, const AcapFeatures& proxy_features,
                           const Eigen::RowVector3d* centroid) {
  if (full.vertex_count() != proxy.full_vertices)
    throw Error("proxy: the reconstructor's mesh has " + std::to_string(full.vertex_count()) +
                " vertices, the proxy's full mesh " + std::to_string(proxy.full_vertices));
  return full.reconstruct(full_features(proxy, proxy_features), centroid);
}

}  // namespace autodt
