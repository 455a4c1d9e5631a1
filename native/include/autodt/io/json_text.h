// JSON text of values that may hold file names, which on Linux are bytes, not necessarily UTF-8.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace autodt {

// True when `bytes` is valid UTF-8 (no overlong forms, no surrogates, nothing above U+10FFFF).
bool is_utf8(const std::string& bytes);

// `bytes` for a message: each byte that is not part of valid UTF-8 written as \xHH ("caf\xE9.obj").
std::string printable_name(const std::string& bytes);

// The JSON text of `j`, as j.dump(indent) writes it, except that a string that is not valid UTF-8
// (where dump() throws) has each byte that is not part of valid UTF-8 written as the escape \udcHH,
// the convention of Python's "surrogateescape": os.fsencode(json.loads(text)) gives the bytes back.
// Never throws for the content of `j`.
std::string json_text(const nlohmann::json& j, int indent = -1);

}  // namespace autodt
