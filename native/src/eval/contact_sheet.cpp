#include "autodt/eval/contact_sheet.h"

#include <algorithm>
#include <array>
#include <cctype>

#include "autodt/core/error.h"

namespace autodt::eval {
namespace {

// 5x7 glyphs, one byte per row (bit 4 is the leftmost column).
using Glyph = std::array<std::uint8_t, 7>;

const Glyph& glyph(char c) {
  static const Glyph letters[26] = {
      {0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11}, {0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E},
      {0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E}, {0x1E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x1E},
      {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F}, {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10},
      {0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F}, {0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11},
      {0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E}, {0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C},
      {0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11}, {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F},
      {0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11}, {0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11},
      {0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}, {0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10},
      {0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D}, {0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11},
      {0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E}, {0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04},
      {0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}, {0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04},
      {0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A}, {0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11},
      {0x11, 0x11, 0x0A, 0x04, 0x04, 0x04, 0x04}, {0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F}};
  static const Glyph digits[10] = {
      {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}, {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E},
      {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}, {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E},
      {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}, {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E},
      {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}, {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08},
      {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}, {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C}};
  static const std::pair<char, Glyph> punctuation[] = {
      {' ', {0, 0, 0, 0, 0, 0, 0}},
      {'.', {0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C}},
      {',', {0x00, 0x00, 0x00, 0x00, 0x0C, 0x04, 0x08}},
      {'-', {0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00}},
      {'_', {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x1F}},
      {'/', {0x01, 0x01, 0x02, 0x04, 0x08, 0x10, 0x10}},
      {':', {0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00}},
      {'(', {0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02}},
      {')', {0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08}},
      {'=', {0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00}},
      {'+', {0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00}},
      {'#', {0x0A, 0x0A, 0x1F, 0x0A, 0x1F, 0x0A, 0x0A}},
      {'%', {0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03}}};
  static const Glyph unknown = {0x0E, 0x11, 0x01, 0x02, 0x04, 0x00, 0x04};
  const unsigned char u = static_cast<unsigned char>(c);
  if (std::isalpha(u)) return letters[std::toupper(u) - 'A'];
  if (std::isdigit(u)) return digits[u - '0'];
  for (const auto& [ch, g] : punctuation)
    if (ch == c) return g;
  return unknown;
}

constexpr int kAdvance = 6;  // glyph width plus one column of spacing
constexpr int kGlyphHeight = 7;

void blit(Image& sheet, const Image& cell, int x0, int y0) {
  for (int y = 0; y < cell.height; ++y)
    for (int x = 0; x < cell.width; ++x) {
      const int sx = x0 + x, sy = y0 + y;
      if (sx < 0 || sy < 0 || sx >= sheet.width || sy >= sheet.height) continue;
      for (int c = 0; c < sheet.channels; ++c)
        sheet.at(sx, sy)[c] = cell.at(x, y)[std::min(c, cell.channels - 1)];
    }
}

// Shortens `text` with a leading "..." to fit `width` pixels.
std::string fit(const std::string& text, int width, int scale) {
  if (text_width(text, scale) <= width) return text;
  const int keep = std::max(0, width / (kAdvance * scale) - 3);
  return "..." + text.substr(text.size() - std::min<std::size_t>(text.size(), keep));
}

}  // namespace

int text_width(const std::string& text, int scale) {
  return text.empty() ? 0 : (static_cast<int>(text.size()) * kAdvance - 1) * scale;
}

void draw_text(Image& image, int x, int y, const std::string& text, int scale, const Eigen::Vector3f& color) {
  std::uint8_t rgb[3];
  for (int c = 0; c < 3; ++c) rgb[c] = static_cast<std::uint8_t>(std::clamp(color[c], 0.0f, 1.0f) * 255.0f + 0.5f);
  const std::uint8_t gray = static_cast<std::uint8_t>((rgb[0] + rgb[1] + rgb[2]) / 3);
  for (std::size_t i = 0; i < text.size(); ++i) {
    const Glyph& g = glyph(text[i]);
    for (int row = 0; row < kGlyphHeight; ++row)
      for (int col = 0; col < 5; ++col) {
        if (!(g[row] & (0x10 >> col))) continue;
        for (int dy = 0; dy < scale; ++dy)
          for (int dx = 0; dx < scale; ++dx) {
            const int px = x + (static_cast<int>(i) * kAdvance + col) * scale + dx, py = y + row * scale + dy;
            if (px < 0 || py < 0 || px >= image.width || py >= image.height) continue;
            std::uint8_t* p = image.at(px, py);
            if (image.channels == 1)
              p[0] = gray;
            else
              for (int c = 0; c < 3; ++c) p[c] = rgb[c];
          }
      }
  }
}

Image contact_sheet(const std::vector<SheetRow>& rows, Renderer& renderer, const SheetOptions& options) {
  if (rows.empty()) throw Error("contact sheet: nothing to draw (no rows)");
  if (options.cell < 32) throw UsageError("contact sheet: cells must be at least 32 pixels, got " + std::to_string(options.cell));
  std::size_t columns = 0;
  for (const auto& row : rows) columns = std::max(columns, row.meshes.size());
  if (columns == 0) throw Error("contact sheet: the rows hold no meshes");
  const int scale = options.cell >= 160 ? 2 : 1;
  const int line = (kGlyphHeight + 3) * scale;
  const int margin = 6;
  const int row_height = line + options.cell + line + margin;
  Image sheet;
  sheet.width = static_cast<int>(columns) * options.cell + 2 * margin;
  sheet.height = static_cast<int>(rows.size()) * row_height + margin;
  sheet.channels = 3;
  sheet.pixels.assign(static_cast<std::size_t>(sheet.width) * sheet.height * 3, 255);
  ShadedStyle style;
  style.shading = options.shading;
  const Eigen::Vector3f ink(0.1f, 0.1f, 0.12f), faint(0.35f, 0.35f, 0.4f);
  const Eigen::Vector3d view = options.view.normalized();
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const SheetRow& row = rows[r];
    const int top = margin + static_cast<int>(r) * row_height;
    draw_text(sheet, margin, top, fit(row.label, sheet.width - 2 * margin, scale), scale, ink);
    if (row.meshes.empty()) continue;
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
    for (const auto& m : row.meshes) {
      lo = lo.cwiseMin(m.V.colwise().minCoeff().transpose());
      hi = hi.cwiseMax(m.V.colwise().maxCoeff().transpose());
    }
    OrthoCamera camera;
    camera.target = (lo + hi) / 2;
    const double radius = std::max(0.5 * (hi - lo).norm(), 1e-9);
    camera.eye = camera.target + 3 * radius * view;
    camera.up = options.up;
    camera.half_extent = 1.02 * radius;
    for (std::size_t c = 0; c < row.meshes.size(); ++c) {
      const int left = margin + static_cast<int>(c) * options.cell;
      const Image cell = renderer.shaded(row.meshes[c].V, row.meshes[c].F, camera, options.cell, options.cell, style);
      blit(sheet, cell, left, top + line);
      if (c < row.captions.size())
        draw_text(sheet, left + 2, top + line + options.cell + 2 * scale,
                  fit(row.captions[c], options.cell - 4, scale), scale, faint);
    }
  }
  return sheet;
}

}  // namespace autodt::eval
