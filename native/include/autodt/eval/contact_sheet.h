// Contact sheets: rows of shaded meshes with labels, so that a person can compare source, truth and
// each method's result row by row without opening Blender.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "autodt/mesh/mesh.h"
#include "autodt/render/renderer.h"

namespace autodt::eval {

// One row: a label drawn above it and one caption under each mesh.
struct SheetRow {
  std::string label;
  std::vector<std::string> captions;  // one per mesh (may be shorter: missing captions are blank)
  std::vector<Mesh> meshes;
};

struct SheetOptions {
  int cell = 192;                          // pixels per mesh (square)
  Eigen::Vector3d view{0.45, 0.35, 1.0};   // direction from the row's centre towards the camera
  Eigen::Vector3d up{0, 1, 0};
  Shading shading = Shading::Smooth;
};

// Renders the rows with `renderer`, one orthographic camera per row (fixed for all its meshes, framing
// the bounding box of them all, so motion within a row stays visible). The sheet is as wide as the
// longest row. Throws autodt::Error when there is no row or no mesh, or options.cell < 32.
Image contact_sheet(const std::vector<SheetRow>& rows, Renderer& renderer, const SheetOptions& options = {});

// Draws `text` with the built-in 5x7 bitmap font (ASCII letters without case, digits and common
// punctuation; anything else shows as '?') with its top-left corner at (x, y), each font pixel
// `scale` image pixels; clipped to the image. Works on 1- and 3-channel images.
void draw_text(Image& image, int x, int y, const std::string& text, int scale, const Eigen::Vector3f& color);

// Width in pixels of draw_text(text, scale).
int text_width(const std::string& text, int scale);

}  // namespace autodt::eval
