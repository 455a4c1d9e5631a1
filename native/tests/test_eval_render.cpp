// Contact sheets: the bitmap font, the layout, `autodt render` and its bad input.
#include <gtest/gtest.h>

#include <fstream>

#include "autodt/core/error.h"
#include "autodt/eval/contact_sheet.h"
#include "test_data.h"

namespace fs = std::filesystem;
using autodt::test::run_cli;
using autodt::test::TempDir;

namespace {

int dark_pixels(const autodt::Image& image, int x0, int y0, int x1, int y1) {
  int n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x)
      if (image.at(x, y)[0] < 200) ++n;
  return n;
}

// Width and height from a PNG's IHDR chunk.
std::pair<int, int> png_size(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  unsigned char header[24] = {};
  in.read(reinterpret_cast<char*>(header), 24);
  auto be = [&](int at) { return (header[at] << 24) | (header[at + 1] << 16) | (header[at + 2] << 8) | header[at + 3]; };
  EXPECT_EQ(header[1], 'P');
  EXPECT_EQ(header[2], 'N');
  return {be(16), be(20)};
}

}  // namespace

TEST(EvalRender, BitmapFontDrawsInsideItsBox) {
  autodt::Image image;
  image.width = 80;
  image.height = 20;
  image.channels = 3;
  image.pixels.assign(80 * 20 * 3, 255);
  EXPECT_EQ(autodt::eval::text_width("ab1", 2), (3 * 6 - 1) * 2);
  autodt::eval::draw_text(image, 2, 2, "ab1", 2, {0, 0, 0});
  EXPECT_GT(dark_pixels(image, 2, 2, 2 + 34, 2 + 14), 40);
  EXPECT_EQ(dark_pixels(image, 37, 0, 80, 20), 0);
  EXPECT_EQ(dark_pixels(image, 0, 17, 80, 20), 0);
  // Letters differ from each other, and drawing off the image is clipped, not a crash.
  autodt::Image a = image, b = image;
  std::fill(a.pixels.begin(), a.pixels.end(), 255);
  std::fill(b.pixels.begin(), b.pixels.end(), 255);
  autodt::eval::draw_text(a, 0, 0, "o", 1, {0, 0, 0});
  autodt::eval::draw_text(b, 0, 0, "q", 1, {0, 0, 0});
  EXPECT_NE(a.pixels, b.pixels);
  autodt::eval::draw_text(image, 75, 15, "overflow", 3, {0, 0, 0});
}

TEST(EvalRender, SheetHasOneRowPerSetWithShadedMeshes) {
  auto renderer = autodt::make_renderer();
  autodt::eval::SheetRow row{"spheres", {"one", "two"}, {autodt::test::icosphere(2), autodt::test::icosphere(1)}};
  row.meshes[1].V.col(0) *= 2.0;
  autodt::eval::SheetOptions options;
  options.cell = 64;
  const auto sheet = autodt::eval::contact_sheet({row, {"alone", {}, {autodt::test::icosphere(1)}}}, *renderer, options);
  EXPECT_EQ(sheet.channels, 3);
  EXPECT_EQ(sheet.width, 2 * 64 + 12);
  const int row_height = (sheet.height - 6) / 2;
  // Each drawn cell shows the mesh (non-white pixels); the empty slot of the second row stays white.
  EXPECT_GT(dark_pixels(sheet, 6, 6 + 10, 6 + 64, 6 + 10 + 64), 200);
  EXPECT_GT(dark_pixels(sheet, 6 + 64, 6 + 10, 6 + 128, 6 + 10 + 64), 200);
  EXPECT_EQ(dark_pixels(sheet, 6 + 64, 6 + row_height + 10, 6 + 128, 6 + row_height + 10 + 64), 0);
  EXPECT_THROW(autodt::eval::contact_sheet({}, *renderer, options), autodt::Error);
}

TEST(EvalRender, CommandWritesAPngAndRejectsBadInput) {
  TempDir tmp;
  fs::create_directories(tmp / "a");
  fs::create_directories(tmp / "b");
  for (int i = 0; i < 3; ++i) {
    autodt::test::write_fixture(tmp / "a" / (std::to_string(i) + ".obj"), autodt::test::icosphere(1));
    autodt::test::write_fixture(tmp / "b" / (std::to_string(i) + ".obj"), autodt::test::icosphere(2));
  }
  const std::string a = " '" + (tmp / "a").string() + "'", b = " '" + (tmp / "b").string() + "'";
  const fs::path sheet = tmp / "sheet.png";
  auto r = run_cli("render" + a + b + " '" + (tmp / "a" / "1.obj").string() + "' --columns 2 --cell 48 --label A --flat"
                   " --view 0,0,1 --output '" + sheet.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("3 rows"), std::string::npos) << r.out;
  EXPECT_EQ(png_size(sheet).first, 2 * 48 + 12);

  const std::string out = " --output '" + (tmp / "bad.png").string() + "'";
  EXPECT_EQ(run_cli("render" + a).exit_code, 2);  // no --output
  EXPECT_EQ(run_cli("render --output x.png").exit_code, 2);  // nothing to draw
  auto missing = run_cli("render /nonexistent/set" + out);
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("/nonexistent/set: no such file or folder"), std::string::npos) << missing.err;
  std::ofstream(tmp / "notes.txt") << "x";
  EXPECT_EQ(run_cli("render '" + (tmp / "notes.txt").string() + "'" + out).exit_code, 1);
  EXPECT_EQ(run_cli("render" + a + out + " --view 0,0").exit_code, 2);
  EXPECT_EQ(run_cli("render" + a + out + " --label x --label y").exit_code, 2);
  EXPECT_EQ(run_cli("render" + a + out + " --cell 8").exit_code, 2);
  EXPECT_FALSE(fs::exists(tmp / "bad.png"));
}
