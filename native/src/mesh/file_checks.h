// Checks of a mesh file's text that OpenMesh's readers skip (internal to autodt_mesh).
//
// OpenMesh trusts what a file says: a header's counts are looped over past the end of the file, a
// value that does not parse ("nan" in an ASCII OFF, PLY or STL) stops its stream and leaves every
// later value uninitialised (a face then refers to a random vertex), and an OBJ `v` line it cannot
// parse or a face with a repeated corner is dropped without a word, and a few bad inputs make the
// reader loop forever or assert. read_mesh runs these checks before the reader (and OBJ's line counts
// after it), so such a file fails with one line naming the file and the first wrong value.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>

namespace autodt::mesh_detail {

// `text` is the whole file. Each throws autodt::Error naming `path`.

// ASCII OFF (any of the OFF / COFF / NOFF / STOFF ... headers): the header's vertex and face counts
// against the lines that follow, each vertex's first three values finite numbers, each face's corner
// count and corners integers referring to listed vertices, and no comment ('#': OpenMesh does not skip
// them, so it would read other counts). A binary OFF is refused (OpenMesh trusts its face sizes).
void check_off(const std::filesystem::path& path, const std::string& text);

// PLY: the header's element counts against the size of the body (binary: the bytes its properties
// take; ASCII: one line per element), and in an ASCII body every vertex value a finite number and
// every face corner an integer referring to a listed vertex.
void check_ply(const std::filesystem::path& path, const std::string& text);

// STL: a binary file's triangle count against its size; in an ASCII file every `vertex` line's three
// coordinates finite numbers.
void check_stl(const std::filesystem::path& path, const std::string& text);

// OBJ: every `v` line's coordinates finite numbers, and every `f` line's corners indices of vertices
// (texture coordinates, normals) listed before it, no vertex twice (OpenMesh asserts on some bad
// corners and drops a face with a repeated one).
void check_obj(const std::filesystem::path& path, const std::string& text);
// After OpenMesh read `vertices_read` vertices and `faces_read` faces: as many as the file has `v`
// and `f` lines.
void check_obj_counts(const std::filesystem::path& path, const std::string& text, std::size_t vertices_read,
                      std::size_t faces_read);

}  // namespace autodt::mesh_detail
