// Writing a synthetic pair to disk: four mesh folders and synthetic.json, swapped in whole.
#include <unistd.h>

#include <cstdio>
#include <nlohmann/json.hpp>
#include <system_error>

#include "autodt/core/error.h"
#include "autodt/io/staged_output.h"
#include "internal.h"

namespace fs = std::filesystem;

namespace autodt::synth {
namespace {

std::string file_name(int i) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%03d.obj", i);
  return buffer;
}

nlohmann::json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json pose_json(const Pose& pose, const std::string& file) {
  nlohmann::json rotations = nlohmann::json::array();
  for (const auto& r : pose.rotations) rotations.push_back(vec(r));
  return {{"file", file}, {"label", pose.label}, {"params", pose.params}, {"rotations", rotations}};
}

nlohmann::json character_json(const Character& c) {
  nlohmann::json bones = nlohmann::json::array();
  for (int b = 0; b < c.skeleton.size(); ++b)
    bones.push_back({{"name", c.skeleton.names[b]},
                     {"parent", c.skeleton.parent[b]},
                     {"head", vec(c.skeleton.head[b])},
                     {"tail", vec(c.skeleton.tail[b])}});
  return {{"name", c.name}, {"vertices", c.rest.V.rows()}, {"faces", c.rest.F.rows()}, {"bones", bones}};
}

// Poses `character` in each of `poses` into folder/NNN.obj; returns the poses' JSON.
nlohmann::json write_set(const Character& character, const std::vector<Pose>& poses, const fs::path& folder) {
  fs::create_directories(folder);
  nlohmann::json list = nlohmann::json::array();
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const std::string name = file_name(static_cast<int>(i));
    write_obj(folder / name, pose_character(character, poses[i]), character.rest.F);
    list.push_back(pose_json(poses[i], name));
  }
  return list;
}

}  // namespace

void write_pair(const SyntheticPair& pair, const fs::path& folder) {
  if (folder.empty()) throw UsageError("output folder is empty");
  if (fs::exists(folder)) {
    if (!fs::is_directory(folder)) throw Error("output " + folder.string() + " exists and is not a folder");
    remove_dead_temporaries(folder);
    if (!fs::is_empty(folder) && !fs::exists(folder / "synthetic.json"))
      throw Error("output " + folder.string() +
                  " is not empty and holds no synthetic.json: refusing to replace a folder this generator did not write");
  }
  StagedDirectory staged(folder, EarlierContents::replaced);
  const fs::path& staging = staged.staging();

  nlohmann::json j;
  j["generator"] = "autodt synthetic pairs";
  j["version"] = kGeneratorVersion;
  j["pair"] = pair.name;
  j["seed"] = pair.seed;
  j["density"] = pair.density;
  j["rest"] = file_name(0);
  j["source"] = character_json(pair.source);
  j["target"] = character_json(pair.target);
  j["rotation_convention"] =
      "per bone, a rotation vector (axis times angle, radians) about the bone's rest head, in the frame of its posed "
      "parent; linear blend skinning";
  j["poses"]["source_train"] = write_set(pair.source, pair.source_train, staging / "source_train");
  j["poses"]["target_train"] = write_set(pair.target, pair.target_train, staging / "target_train");
  j["poses"]["test"] = write_set(pair.source, pair.test, staging / "source_test");
  write_set(pair.target, pair.test, staging / "target_truth");
  j["test_folders"] = {"source_test", "target_truth"};
  if (!pair.walk.empty()) {
    j["poses"]["walk"] = write_set(pair.source, pair.walk, staging / "source_walk");
    write_set(pair.target, pair.walk, staging / "target_walk_truth");
    j["walk_folders"] = {"source_walk", "target_walk_truth"};
  }
  write_file_atomically(staging / "synthetic.json", j.dump() + "\n");

  staged.commit();
}

}  // namespace autodt::synth
