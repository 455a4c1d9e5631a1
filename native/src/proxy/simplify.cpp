// make_proxy: OpenMesh's Decimater simplifies the rest mesh; a small module of ours records which
// vertex each collapse merged into, and the map looks for each removed vertex's nearest proxy
// triangle around the proxy vertex it ended in (the surface near it, topologically: a hand resting
// on a thigh maps onto the hand).
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModAspectRatioT.hh>
#include <OpenMesh/Tools/Decimater/ModNormalFlippingT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>

#include <algorithm>
#include <limits>
#include <vector>

#include "autodt/core/error.h"
#include "autodt/proxy/proxy.h"

namespace autodt {
namespace {

struct ProxyTraits : public OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
  using Normal = OpenMesh::Vec3d;
  VertexAttributes(OpenMesh::Attributes::Status);
  EdgeAttributes(OpenMesh::Attributes::Status);
  HalfedgeAttributes(OpenMesh::Attributes::Status);
  FaceAttributes(OpenMesh::Attributes::Status | OpenMesh::Attributes::Normal);
};
using OmMesh = OpenMesh::TriMesh_ArrayKernelT<ProxyTraits>;

// Records, for every collapsed vertex, the vertex it was merged into (a binary module that allows
// every collapse: the Decimater calls each module before a collapse it performs).
template <typename MeshT>
class ModCollapseRecordT : public OpenMesh::Decimater::ModBaseT<MeshT> {
public:
  DECIMATING_MODULE(ModCollapseRecordT, MeshT, CollapseRecord);
  explicit ModCollapseRecordT(MeshT& mesh) : Base(mesh, true), merged_into(mesh.n_vertices(), -1) {}
  void preprocess_collapse(const CollapseInfo& ci) override { merged_into[ci.v0.idx()] = ci.v1.idx(); }
  std::vector<int> merged_into;
};

// The point of triangle (a, b, c) nearest to p, as barycentric coordinates (Ericson, "Real-Time
// Collision Detection", 5.1.5: the Voronoi regions of the corners, then of the edges, then the face).
Eigen::Vector3d closest_barycentric(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                    const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return {1, 0, 0};
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return {0, 1, 0};
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double t = d1 / (d1 - d3);
    return {1 - t, t, 0};
  }
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return {0, 0, 1};
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double t = d2 / (d2 - d6);
    return {1 - t, 0, t};
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return {0, 1 - t, t};
  }
  const double denom = va + vb + vc;
  if (!(std::abs(denom) > 0)) return {1, 0, 0};  // a degenerate triangle: its first corner
  const double v = vb / denom, w = vc / denom;
  return {std::max(0.0, 1 - v - w), v, w};  // rounding can take 1 - v - w an ulp below 0
}

void check_input(const MatrixX3d& rest, const MatrixX3i& F) {
  if (!rest.allFinite()) throw Error("proxy: the rest mesh has non-finite coordinates");
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      if (F(f, k) < 0 || F(f, k) >= rest.rows())
        throw Error("proxy: triangle " + std::to_string(f) + " refers to vertex " + std::to_string(F(f, k)) +
                    ", outside the mesh's " + std::to_string(rest.rows()) + " vertices");
}

}  // namespace

Proxy identity_proxy(int vertices, const MatrixX3i& F) {
  Proxy p;
  p.full_vertices = vertices;
  p.kept = Eigen::VectorXi::LinSpaced(vertices, 0, vertices - 1);
  p.F = F;
  p.corners.resize(vertices, 3);
  p.weights = MatrixX3d::Zero(vertices, 3);
  for (int v = 0; v < vertices; ++v) {
    p.corners.row(v).setConstant(v);
    p.weights(v, 0) = 1;
  }
  return p;
}

Proxy make_proxy(const MatrixX3d& rest, const MatrixX3i& F, const ProxyOptions& options) {
  if (options.vertices < 0 || (options.vertices > 0 && options.vertices < 4))
    throw UsageError("proxy: the proxy vertex count must be 0 (no proxy) or at least 4, not " +
                     std::to_string(options.vertices));
  check_input(rest, F);
  const int nv = static_cast<int>(rest.rows());
  if (options.vertices == 0 || nv <= options.vertices) return identity_proxy(nv, F);

  OmMesh mesh;
  std::vector<OmMesh::VertexHandle> handles(nv);
  for (int v = 0; v < nv; ++v) handles[v] = mesh.add_vertex(OmMesh::Point(rest(v, 0), rest(v, 1), rest(v, 2)));
  {
    // OpenMesh reports a face it cannot add on its error stream before returning an invalid handle;
    // our own message says the same in one line.
    ::omerr().disable();
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
      const OmMesh::FaceHandle added = mesh.add_face(handles[F(f, 0)], handles[F(f, 1)], handles[F(f, 2)]);
      if (!added.is_valid()) {
        ::omerr().enable();
        throw Error("proxy: the mesh is not manifold at triangle " + std::to_string(f) + " (" +
                    std::to_string(F(f, 0)) + ", " + std::to_string(F(f, 1)) + ", " + std::to_string(F(f, 2)) +
                    "): an edge of three or more triangles, a repeated triangle or a vertex whose triangles "
                    "form several fans; the simplifier cannot hold it (set the proxy size to 0 to train on the full mesh)");
      }
    }
    ::omerr().enable();
  }
  mesh.update_face_normals();

  using Decimater = OpenMesh::Decimater::DecimaterT<OmMesh>;
  Decimater decimater(mesh);
  OpenMesh::Decimater::ModQuadricT<OmMesh>::Handle quadric;
  OpenMesh::Decimater::ModNormalFlippingT<OmMesh>::Handle flipping;
  OpenMesh::Decimater::ModAspectRatioT<OmMesh>::Handle aspect;
  typename ModCollapseRecordT<OmMesh>::Handle record;
  decimater.add(quadric);
  decimater.add(flipping);
  decimater.add(aspect);
  decimater.add(record);
  decimater.module(quadric).unset_max_err();
  // Collapses that turn a triangle by more than 60 degrees change the surface's shape, not only its
  // sampling; ACAP's cotangent weights dislike needles (aspect ratio above 5, unless no worse than before).
  decimater.module(flipping).set_max_normal_deviation(60.0);
  decimater.module(aspect).set_aspect_ratio(5.0);
  if (!decimater.initialize()) throw Error("proxy: OpenMesh's Decimater did not initialise");
  decimater.decimate_to(static_cast<size_t>(options.vertices));
  const std::vector<int>& merged_into = decimater.module(record).merged_into;

  Proxy p;
  p.full_vertices = nv;
  std::vector<int> proxy_index(nv, -1);
  std::vector<int> kept;
  for (int v = 0; v < nv; ++v)
    if (!mesh.status(handles[v]).deleted()) {
      proxy_index[v] = static_cast<int>(kept.size());
      kept.push_back(v);
    }
  p.kept = Eigen::Map<const Eigen::VectorXi>(kept.data(), static_cast<Eigen::Index>(kept.size()));
  std::vector<Eigen::Vector3i> faces;
  for (const OmMesh::FaceHandle f : mesh.faces()) {
    if (mesh.status(f).deleted()) continue;
    Eigen::Vector3i tri;
    int k = 0;
    for (const OmMesh::VertexHandle v : mesh.fv_range(f)) tri[k++] = proxy_index[v.idx()];
    faces.push_back(tri);
  }
  p.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (std::size_t f = 0; f < faces.size(); ++f) p.F.row(static_cast<Eigen::Index>(f)) = faces[f].transpose();

  // The map: kept vertices to themselves; every other one to its nearest triangle among those within
  // two rings of the proxy vertex its collapses ended in (what it was merged into lies within about
  // one proxy edge of it, so its nearest point lies on those triangles).
  p.corners.resize(nv, 3);
  p.weights = MatrixX3d::Zero(nv, 3);
  std::vector<int> candidates;
  std::vector<OmMesh::VertexHandle> ring;
  for (int v = 0; v < nv; ++v) {
    if (proxy_index[v] >= 0) {
      p.corners.row(v).setConstant(proxy_index[v]);
      p.weights(v, 0) = 1;
      continue;
    }
    int root = v;
    while (mesh.status(handles[root]).deleted()) root = merged_into[root];
    ring.assign(1, handles[root]);
    for (const OmMesh::VertexHandle u : mesh.vv_range(handles[root])) {
      ring.push_back(u);
      for (const OmMesh::VertexHandle w : mesh.vv_range(u)) ring.push_back(w);
    }
    candidates.clear();
    for (const OmMesh::VertexHandle u : ring)
      for (const OmMesh::FaceHandle f : mesh.vf_range(u)) candidates.push_back(f.idx());
    std::sort(candidates.begin(), candidates.end());
    candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
    const Eigen::Vector3d x = rest.row(v).transpose();
    double best = std::numeric_limits<double>::infinity();
    for (const int f : candidates) {
      int corner[3], k = 0;
      for (const OmMesh::VertexHandle u : mesh.fv_range(OmMesh::FaceHandle(f))) corner[k++] = u.idx();
      const Eigen::Vector3d a = rest.row(corner[0]).transpose(), b = rest.row(corner[1]).transpose(),
                            c = rest.row(corner[2]).transpose();
      const Eigen::Vector3d bary = closest_barycentric(x, a, b, c);
      const double d = (bary[0] * a + bary[1] * b + bary[2] * c - x).squaredNorm();
      if (d < best) {
        best = d;
        for (int i = 0; i < 3; ++i) p.corners(v, i) = proxy_index[corner[i]];
        p.weights.row(v) = bary.transpose();
      }
    }
    if (candidates.empty()) {  // a collapse never leaves a vertex without triangles; kept as a guard
      p.corners.row(v).setConstant(proxy_index[root]);
      p.weights(v, 0) = 1;
    }
  }
  return p;
}

MatrixX3d proxy_shape(const Proxy& proxy, const MatrixX3d& full_shape) {
  if (full_shape.rows() != proxy.full_vertices)
    throw Error("proxy: a shape has " + std::to_string(full_shape.rows()) + " vertices, the proxy's full mesh " +
                std::to_string(proxy.full_vertices));
  if (proxy.is_identity()) return full_shape;
  MatrixX3d out(proxy.vertex_count(), 3);
  for (int k = 0; k < proxy.vertex_count(); ++k) out.row(k) = full_shape.row(proxy.kept[k]);
  return out;
}

ShapeSet proxy_shape_set(const Proxy& proxy, const ShapeSet& full) {
  ShapeSet out;
  out.names = full.names;
  out.paths = full.paths;
  out.F = proxy.F;
  out.shapes.reserve(full.shapes.size());
  for (const MatrixX3d& shape : full.shapes) out.shapes.push_back(proxy_shape(proxy, shape));
  return out;
}

}  // namespace autodt
