// The CPU backend of Renderer::silhouettes() (internal to autodt_render): GL's coverage rule in
// integer arithmetic, giving OSMesa's (llvmpipe's) pixels without a GL context. See
// silhouette_rasterizer.cpp for the rule and how far the agreement goes.
#pragma once

#include <cstdint>
#include <vector>

#include "autodt/render/renderer.h"
#include "render_common.h"

namespace autodt::render_detail {

// One per thread (it keeps per-mesh buffers between calls). The images are those of
// Renderer::silhouettes(); a face with a non-finite vertex is not drawn. Throws autodt::Error for a
// face index out of range, a camera whose eye is its target, and a size outside [1, 16384]
// (llvmpipe's largest viewport).
class SilhouetteRasterizer {
public:
  // Per vertex and view: the snapped window coordinates (1/256 pixel), and the pixel columns and
  // rows a face through it can reach: a face covers centres only in columns [min cx, max fx] and
  // rows [min cy, max fy] (see pixel_range). One struct, so a face reads three cache lines.
  struct Projected {
    std::int32_t x, y, cx, fx, cy, fy;
  };

  std::vector<Image> silhouettes(const MatrixX3d& V, const MatrixX3i& F, const std::vector<OrthoCamera>& cameras,
                                 int size);

private:
  void upload(const MatrixX3d& V, const MatrixX3i& F);
  void project(const OrthoCamera& camera, int size);
  void draw(int size, Image& image);
  void draw_far_face(std::size_t f, int size, Image& image);

  std::vector<float> xyz_;             // #V by 3, as GL receives them
  std::vector<std::uint32_t> index_;   // 3 per face
  SurfaceBoundary boundary_;           // of index_, kept while the faces stay the same
  std::vector<Projected> projected_;
  std::vector<float> fx_, fy_;         // the window coordinates before rounding (faces reaching far out)
  std::vector<std::uint8_t> far_;      // per vertex: 1 beyond the guard band, 2 not finite
  bool any_far_ = false;
  std::vector<std::uint32_t> kept_;    // the faces a view fills
};

}  // namespace autodt::render_detail
