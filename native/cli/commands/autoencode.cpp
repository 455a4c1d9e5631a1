// autodt autoencode: shapes through one side's VAE of a trained model (what the VAE keeps of them).
#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "autodt/core/error.h"
#include "autodt/io/staged_output.h"
#include "autodt/mesh/shape_set.h"
#include "autodt/vcgan/model.h"
#include "autodt/io/json_text.h"
#include "command.h"

namespace fs = std::filesystem;

namespace autodt::cli {
namespace {

int run_autoencode(const Args& args) {
  const std::string side_name = args.get_or("side", "target");
  if (side_name != "target" && side_name != "source")
    throw UsageError("--side must be source or target, got '" + side_name + "'");
  const ModelSide side = side_name == "target" ? ModelSide::target : ModelSide::source;
  const std::string input = args.required("input"), output = args.required("output");
  const TransferModel model = TransferModel::load(args.required("model"));
  const ShapeSet set = load_shape_set(input, ShapeSetOptions{1});
  const MatrixX3i& faces = side == ModelSide::target ? model.target_faces() : model.source_faces();
  const auto rest_vertices = side == ModelSide::target ? model.target_rest().rows() : model.source_rest().rows();
  if (set.vertex_count() != rest_vertices || !same_triangles(set.F, faces)) {
    throw Error("input " + input + " has " + std::to_string(set.vertex_count()) + " vertices" +
                (set.vertex_count() == rest_vertices ? " but another face list" : "") + ": not the model's " + side_name +
                " mesh (" + std::to_string(rest_vertices) + " vertices; --side picks the character)");
  }
  const std::vector<std::string> names = obj_output_names(set.paths, set.names);
  const std::vector<MatrixX3d> out = model.autoencode(set.shapes, side, thread_count(args));
  StagedDirectory staged(output);
  std::vector<std::string> written;
  for (size_t k = 0; k < out.size(); ++k) {
    write_obj(staged.file(names[k]), out[k], faces);
    written.push_back(names[k]);
  }
  // Made before anything moves into place, so that nothing can fail after.
  const std::string report =
      json_text({{"shapes", out.size()}, {"side", side_name}, {"output", output}, {"files", written}}) + "\n";
  staged.commit();
  if (args.has("json")) {
    std::cout << report;
  } else {
    std::printf("autoencoded %zu %s shape(s) to %s\n", out.size(), side_name.c_str(), output.c_str());
  }
  return 0;
}

}  // namespace

AUTODT_REGISTER_COMMAND((CommandSpec{
    "autoencode",
    "shapes of one character through its VAE in a trained model (the floor of any transfer)",
    "usage: autodt autoencode --model DIR --input SET --output DIR [--side target|source] [--json]\n\n"
    "Each shape of SET (a folder or one mesh file, that character's connectivity) is encoded by the\n"
    "model's VAE of that side (ACAP features relative to its rest, the encoder's mean), decoded and\n"
    "reconstructed, and written as an OBJ of the same name, placed at its input's centroid. On the\n"
    "target side, `autodt evaluate` of the result against the input is the error of the truth itself\n"
    "through the target VAE: the floor of any transfer through the latent space, whatever the\n"
    "generators do. Nothing is written unless every shape succeeds.\n\n"
    "  --model DIR     a folder written by autodt train\n"
    "  --input SET     a folder of meshes or one mesh file of that side's character\n"
    "  --output DIR    where the OBJs go (created; files of the same name are replaced)\n"
    "  --side S        target (default) or source\n"
    "  --threads N     worker threads (default: all cores)\n"
    "  --json          one JSON object: shapes, side, output, files\n",
    {{"model"}, {"input"}, {"output"}, {"side"}, {"threads"}, {"json", false}},
    0,
    0,
    run_autoencode}));

}  // namespace autodt::cli
