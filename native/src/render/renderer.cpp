// The default renderer: silhouettes from the CPU rasteriser, shading from OSMesa on demand.
#include "autodt/render/renderer.h"

#include "silhouette_rasterizer.h"

namespace autodt {
namespace {

class DefaultRenderer final : public Renderer {
public:
  Image silhouette(const MatrixX3d& V, const MatrixX3i& F, const OrthoCamera& camera, int size) override {
    return silhouettes_.silhouettes(V, F, {camera}, size).front();
  }
  std::vector<Image> silhouettes(const MatrixX3d& V, const MatrixX3i& F, const std::vector<OrthoCamera>& cameras,
                                 int size) override {
    return silhouettes_.silhouettes(V, F, cameras, size);
  }
  Image shaded(const MatrixX3d& V, const MatrixX3i& F, const OrthoCamera& camera, int width, int height,
               const ShadedStyle& style) override {
    if (!gl_) gl_ = make_osmesa_renderer();
    return gl_->shaded(V, F, camera, width, height, style);
  }

private:
  render_detail::SilhouetteRasterizer silhouettes_;
  std::unique_ptr<Renderer> gl_;  // created by the first shaded(): silhouettes never touch GL
};

}  // namespace

std::unique_ptr<Renderer> make_renderer() { return std::make_unique<DefaultRenderer>(); }

}  // namespace autodt
