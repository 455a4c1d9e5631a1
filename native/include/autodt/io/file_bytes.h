// Whole files read into memory, sized first: a stream copy (out << in.rdbuf()) stops silently when
// memory runs out, and a check then blamed the file (a valid mesh said to hold fewer face lines than
// were read, a model file said to be damaged).
#pragma once

#include <filesystem>
#include <string>

namespace autodt {

// Reads the file at `path` into `bytes`; false when it cannot be opened or read whole. Throws
// autodt::OutOfMemory ("reading <path>") when there is no room for it.
bool read_file_bytes(const std::filesystem::path& path, std::string& bytes);

}  // namespace autodt
