// Writes the fuzzers' seed corpus: small valid files of every format the targets read, made here
// (nothing downloaded, no real meshes). Usage: autodt-fuzz-seeds DIR; writes DIR/<target>/*.
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "autodt/io/npy.h"
#include "autodt/lfd/lfd.h"
#include "autodt/mesh/mesh.h"
#include "autodt/vcgan/config.h"
#include "vcgan/model_files.h"

namespace fs = std::filesystem;
using namespace autodt;

namespace {

// A unit cube as 12 triangles.
Mesh cube() {
  Mesh m;
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i) m.V.row(i) << (i & 1), (i >> 1) & 1, (i >> 2) & 1;
  m.F.resize(12, 3);
  m.F << 0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5;
  return m;
}

void put(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << bytes;
}

template <class T>
void append(std::string& out, T value) {
  out.append(reinterpret_cast<const char*>(&value), sizeof value);
}

std::string off_text(const Mesh& m, const std::string& keyword) {
  std::string s = keyword + "\n# a comment\n" + std::to_string(m.V.rows()) + " " + std::to_string(m.F.rows()) + " 0\n";
  for (int i = 0; i < m.V.rows(); ++i) {
    s += std::to_string(m.V(i, 0)) + " " + std::to_string(m.V(i, 1)) + " " + std::to_string(m.V(i, 2));
    if (keyword == "COFF") s += " 255 0 0 255";
    s += "\n";
  }
  for (int f = 0; f < m.F.rows(); ++f)
    s += "3 " + std::to_string(m.F(f, 0)) + " " + std::to_string(m.F(f, 1)) + " " + std::to_string(m.F(f, 2)) + "\n";
  s += "4 0 1 3 2\n";
  return s;
}

std::string ply(const Mesh& m, bool binary) {
  std::string s = std::string("ply\nformat ") + (binary ? "binary_little_endian" : "ascii") +
                  " 1.0\ncomment seed\nelement vertex " + std::to_string(m.V.rows()) +
                  "\nproperty float x\nproperty float y\nproperty float z\nelement face " + std::to_string(m.F.rows()) +
                  "\nproperty list uchar int vertex_indices\nend_header\n";
  for (int i = 0; i < m.V.rows(); ++i)
    for (int c = 0; c < 3; ++c) {
      if (binary) append(s, static_cast<float>(m.V(i, c)));
      else s += std::to_string(m.V(i, c)) + (c == 2 ? "\n" : " ");
    }
  for (int f = 0; f < m.F.rows(); ++f) {
    if (binary) {
      append(s, std::uint8_t{3});
      for (int c = 0; c < 3; ++c) append(s, static_cast<std::int32_t>(m.F(f, c)));
    } else {
      s += "3 " + std::to_string(m.F(f, 0)) + " " + std::to_string(m.F(f, 1)) + " " + std::to_string(m.F(f, 2)) + "\n";
    }
  }
  return s;
}

std::string stl(const Mesh& m, bool binary) {
  std::string s;
  if (binary) {
    s.assign(80, ' ');
    append(s, static_cast<std::uint32_t>(m.F.rows()));
  } else {
    s = "solid seed\n";
  }
  for (int f = 0; f < m.F.rows(); ++f) {
    if (binary) {
      for (int c = 0; c < 3; ++c) append(s, 0.0f);
      for (int k = 0; k < 3; ++k)
        for (int c = 0; c < 3; ++c) append(s, static_cast<float>(m.V(m.F(f, k), c)));
      append(s, std::uint16_t{0});
    } else {
      s += " facet normal 0 0 1\n  outer loop\n";
      for (int k = 0; k < 3; ++k)
        s += "   vertex " + std::to_string(m.V(m.F(f, k), 0)) + " " + std::to_string(m.V(m.F(f, k), 1)) + " " +
             std::to_string(m.V(m.F(f, k), 2)) + "\n";
      s += "  endloop\n endfacet\n";
    }
  }
  if (!binary) s += "endsolid seed\n";
  return s;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: autodt-fuzz-seeds DIR\n";
    return 2;
  }
  const fs::path out = argv[1];
  const Mesh m = cube();
  fs::create_directories(out / "obj");
  write_obj(out / "obj" / "cube.obj", m.V, m.F);
  put(out / "obj" / "quads.obj", "# quads, normals, texture coordinates\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\n"
                                 "vt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3/1/1 4/1/1\nf -1 1 2\ng part\nusemtl x\nf 5 2 3\n");
  put(out / "off" / "cube.off", off_text(m, "OFF"));
  put(out / "off" / "cube_colors.off", off_text(m, "COFF"));
  put(out / "ply" / "cube_ascii.ply", ply(m, false));
  put(out / "ply" / "cube_binary.ply", ply(m, true));
  put(out / "stl" / "cube_ascii.stl", stl(m, false));
  put(out / "stl" / "cube_binary.stl", stl(m, true));

  fs::create_directories(out / "npy");
  write_npy(out / "npy" / "features.npy", std::vector<float>(2 * 4 * 9, 0.5f), {2, 4, 9});
  write_npy(out / "npy" / "vector.npy", {1.0f, 2.0f, 3.0f}, {3});
  {
    std::string f8 = slurp(out / "npy" / "vector.npy");
    const auto at = f8.find("<f4");
    f8.replace(at, 3, "<f8");
    f8.resize(f8.size() - 12);
    for (double x : {1.0, 2.0, 3.0}) append(f8, x);
    put(out / "npy" / "vector_f8.npy", f8);
  }

  fs::create_directories(out / "lfd");
  write_lfd_descriptor(out / "lfd" / "cube.lfd", lfd_descriptors({m.V}, m.F, 1).front());

  // A manifest of a finished model trained on proxies that went direct (checksums filled in, so no
  // weight file is needed), with a typed configuration of the tiny preset and two overrides.
  vcgan::Manifest manifest;
  manifest.config = preset_config(Preset::tiny);
  apply_override(manifest.config, "latent=16");
  apply_override(manifest.config, "gan.batch=8");
  manifest.seed = 7;
  manifest.threads = 1;
  manifest.semantic_pairs = {{"a.obj", "b.obj"}};
  for (auto* s : {&manifest.source, &manifest.target}) {
    s->rest_name = "0.obj";
    s->vertices = 8;
    s->proxy_vertices = 6;
    s->shapes = 4;
    s->fingerprint = 1234567890123ull;
    s->lo.fill(-1);
    s->hi.fill(1);
  }
  manifest.lfd_max = 9000;
  manifest.hubness = 0.75;
  manifest.match_alpha = 0.2;
  manifest.direct_median_rank = 0.5;
  manifest.direct_top1 = 0.6;
  manifest.direct_fits = true;
  manifest.transfer_method = "vcgan";
  manifest.validation_pairs = {{"3.obj", "1.obj"}, {"4.obj", "2.obj"}};
  manifest.candidate_errors = {{"direct", 0.03}, {"retrieval", 0.02}, {"vcgan", 0.01}};
  manifest.finished = vcgan::stage_names();
  manifest.stages["vae_source"] = {1.5, {{"val_recon", 0.01}}};
  for (const auto& name : vcgan::rest_files(manifest)) manifest.files[name] = 0x12345678u;
  for (const auto& stage : manifest.finished)
    for (const auto& name : vcgan::stage_files(manifest, stage)) manifest.files[name] = 0x9abcdef0u;
  const fs::path model = out / "manifest_model";
  fs::create_directories(model);
  vcgan::write_manifest(model, manifest);
  fs::create_directories(out / "manifest");
  fs::rename(model / "manifest.json", out / "manifest" / "finished.json");
  fs::remove_all(model);
  std::cout << "seeds written to " << out.string() << "\n";
  return 0;
}
