#include "file_checks.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <vector>

#include "autodt/core/error.h"

namespace fs = std::filesystem;

namespace autodt::mesh_detail {
namespace {

// The lines of a text, '\r' dropped; `numbers` are 1-based line numbers for messages.
struct Lines {
  explicit Lines(const std::string& text, std::size_t from = 0) : text_(text), at_(from) {}

  // The next line, or false at the end of the text.
  bool next(std::string& line) {
    if (at_ >= text_.size()) return false;
    std::size_t end = text_.find('\n', at_);
    if (end == std::string::npos) end = text_.size();
    line.assign(text_, at_, end - at_);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    at_ = end + 1;
    ++number_;
    return true;
  }
  std::size_t number() const { return number_; }
  std::size_t offset() const { return at_; }  // where the next line starts

private:
  const std::string& text_;
  std::size_t at_;
  std::size_t number_ = 0;
};

std::vector<std::string> tokens(const std::string& line) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    std::size_t j = i;
    while (j < line.size() && !std::isspace(static_cast<unsigned char>(line[j]))) ++j;
    if (j > i) out.push_back(line.substr(i, j - i));
    i = j;
  }
  return out;
}

// Why a whole token is not a coordinate OpenMesh's readers can hold (they read floats: 1e39 was
// dropped, and the vertex with it); empty when it is one.
std::string coordinate_problem(const std::string& token) {
  char* end = nullptr;
  const double x = std::strtod(token.c_str(), &end);
  if (end == token.c_str() || *end != '\0') return "'" + token + "' is not a number";
  if (!std::isfinite(x)) return "'" + token + "' is non-finite (NaN or infinity)";
  if (std::fabs(x) > std::numeric_limits<float>::max()) return "'" + token + "' is out of float range (beyond 3.4e38)";
  return "";
}

bool finite_number(const std::string& token) { return coordinate_problem(token).empty(); }

// A whole token as a non-negative integer no larger than `limit`.
bool count_at_most(const std::string& token, std::uintmax_t limit, std::uintmax_t& value) {
  if (token.empty() || token.size() > 19) return false;
  value = 0;
  for (char c : token) {
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
    value = value * 10 + static_cast<unsigned>(c - '0');
  }
  return value <= limit;
}

bool integer(const std::string& token, long long& value) {
  if (token.empty() || token.size() > 18) return false;
  char* end = nullptr;
  value = std::strtoll(token.c_str(), &end, 10);
  return end != token.c_str() && *end == '\0';
}

[[noreturn]] void fail(const fs::path& path, const std::string& what) { throw Error(path.string() + ": " + what); }

std::string at_line(std::size_t line) { return "line " + std::to_string(line) + ": "; }

// A face line "k i0 i1 ... i(k-1) [more]" (OFF, ASCII PLY) with indices into nv vertices.
void check_face_tokens(const fs::path& path, const std::vector<std::string>& t, std::size_t line, std::uintmax_t face,
                       std::uintmax_t nv, bool extra_allowed) {
  std::uintmax_t k = 0;
  if (t.empty() || !count_at_most(t[0], 1u << 20, k))
    fail(path, at_line(line) + "face " + std::to_string(face + 1) + " has no readable corner count");
  if (t.size() < k + 1 || (!extra_allowed && t.size() != k + 1))
    fail(path, at_line(line) + "face " + std::to_string(face + 1) + " should list " + std::to_string(k) +
                   " corners but lists " + std::to_string(t.size() - 1));
  std::vector<std::uintmax_t> corners;
  for (std::size_t c = 1; c <= k; ++c) {
    std::uintmax_t index = 0;
    if (!count_at_most(t[c], std::numeric_limits<std::uintmax_t>::max() / 16, index) || index >= nv)
      fail(path, at_line(line) + "face " + std::to_string(face + 1) + " refers to vertex '" + t[c] + "', not one of 0.." +
                     std::to_string(nv == 0 ? 0 : nv - 1));
    corners.push_back(index);
  }
  std::sort(corners.begin(), corners.end());
  const auto repeated = std::adjacent_find(corners.begin(), corners.end());
  if (repeated != corners.end())
    fail(path, at_line(line) + "face " + std::to_string(face + 1) + " uses vertex " + std::to_string(*repeated) +
                   " twice (a degenerate face)");
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

void check_off(const fs::path& path, const std::string& text) {
  Lines lines(text);
  std::string line;
  std::vector<std::string> header;
  // A line's content. OpenMesh's OFF reader skips no comments: after a '#' it reads other counts than
  // these checks would (a fuzzed header "OFF 0#2" led it to a face of 2^31 corners), and after a
  // comment line it reads no vertices, so a '#' anywhere in an ASCII OFF is refused.
  const auto content = [&](const std::string& l) {
    if (l.find('#') != std::string::npos)
      fail(path, at_line(lines.number()) + "a comment ('#'), which OpenMesh's OFF reader does not skip");
    return l;
  };
  // The keyword ([ST][C][N][4][n]OFF), possibly followed by BINARY and the counts.
  while (lines.next(line)) {
    header = tokens(content(line));
    if (!header.empty()) break;
  }
  if (header.empty() || header[0].size() < 3 || header[0].compare(header[0].size() - 3, 3, "OFF") != 0)
    fail(path, "no OFF header");
  // OpenMesh takes its flags from anywhere in the keyword ("OFFFnOCOCOFF" passed for one), and 4OFF /
  // nOFF change the layout: only the keywords whose layout these checks know are read.
  static const std::vector<std::string> known = {"OFF", "COFF", "NOFF", "CNOFF", "STOFF", "STCOFF", "STNOFF", "STCNOFF"};
  if (std::find(known.begin(), known.end(), header[0]) == known.end())
    fail(path, "the OFF keyword '" + header[0] + "' is not one of OFF, COFF, NOFF, CNOFF, STOFF, STCOFF, STNOFF, STCNOFF");
  // OpenMesh's binary OFF reader trusts every face's corner count (a fuzzed file made it allocate
  // without limit), and these checks would have to parse the whole layout to bound it: not read.
  if (header.size() > 1 && header[1] == "BINARY")
    fail(path, "binary OFF is not read (save it as ASCII OFF, OBJ or PLY)");
  // A control byte (a NUL, say) ends OpenMesh's number where these checks read on (fuzz_mesh_off).
  const auto control = std::find_if(text.begin(), text.end(), [](unsigned char c) {
    return c < 0x20 && c != '\t' && c != '\n' && c != '\r' && c != '\v' && c != '\f';
  });
  if (control != text.end())
    fail(path, "a control byte (code " + std::to_string(static_cast<int>(static_cast<unsigned char>(*control))) +
                   ") at byte " + std::to_string(control - text.begin()) + ": not an ASCII OFF");
  // OpenMesh reads the counts from the line after the keyword's: anything else on the keyword's line
  // would make it read other counts than these checks (found by fuzz_mesh_off).
  if (header.size() > 1)
    fail(path, "the OFF keyword's line holds more than the keyword; the counts go on the next line");
  // OpenMesh reads three counts (vertices, faces, edges) wherever they are; they must be one line's.
  std::vector<std::string> counts;
  while (counts.empty() && lines.next(line)) counts = tokens(content(line));
  std::uintmax_t nv = 0, nf = 0, ne = 0;
  if (counts.size() != 3 || !count_at_most(counts[2], std::numeric_limits<std::uintmax_t>::max() / 16, ne))
    fail(path, at_line(lines.number()) + "the counts line should hold three whole numbers (vertices, faces, edges)");
  // No vertex line is shorter than "0 0 0" and no face line than "3 0 1 2".
  if (counts.size() < 2 || !count_at_most(counts[0], text.size() / 6, nv) || !count_at_most(counts[1], text.size() / 8, nf))
    fail(path, "the OFF header's vertex and face counts are unreadable or more than the file's " +
                   std::to_string(text.size()) + " bytes can hold");
  for (std::uintmax_t v = 0; v < nv;) {
    if (!lines.next(line))
      fail(path, "the header claims " + std::to_string(nv) + " vertices but the file ends after " + std::to_string(v));
    const auto t = tokens(content(line));
    if (t.empty()) continue;
    if (t.size() < 3 || !finite_number(t[0]) || !finite_number(t[1]) || !finite_number(t[2]))
      fail(path, at_line(lines.number()) + "vertex " + std::to_string(v + 1) +
                     " has a non-finite or unreadable coordinate (NaN or infinity)");
    // Colours, normals and texture coordinates follow only where the keyword announces them (COFF,
    // NOFF, STOFF); they are numbers. Anything else is read by OpenMesh as the next vertex.
    if ((header[0] == "OFF" && t.size() != 3) || !std::all_of(t.begin(), t.end(), finite_number))
      fail(path, at_line(lines.number()) + "vertex " + std::to_string(v + 1) + " has values other than its " +
                     (header[0] == "OFF" ? "three coordinates" : "coordinates and the numbers its keyword announces"));
    ++v;
  }
  for (std::uintmax_t f = 0; f < nf;) {
    if (!lines.next(line))
      fail(path, "the header claims " + std::to_string(nf) + " faces but the file ends after " + std::to_string(f));
    const auto t = tokens(content(line));
    if (t.empty()) continue;
    check_face_tokens(path, t, lines.number(), f, nv, /*extra_allowed=*/true);  // a face color may follow
    if (std::stoull(t[0]) < 3)  // a readable count: check_face_tokens passed it
      fail(path, at_line(lines.number()) + "face " + std::to_string(f + 1) + " has fewer than 3 corners");
    if (!std::all_of(t.begin(), t.end(), finite_number))
      fail(path, at_line(lines.number()) + "face " + std::to_string(f + 1) + " has values that are not numbers");
    ++f;
  }
}

void check_ply(const fs::path& path, const std::string& text) {
  struct Property {
    std::string name;
    std::size_t bytes = 0;        // scalar size, or the list's count size
    std::size_t item_bytes = 0;   // list items (0: a scalar)
  };
  struct Element {
    std::string name;
    std::uintmax_t count = 0;
    std::vector<Property> properties;
  };
  auto type_bytes = [](const std::string& t) -> std::size_t {
    if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
    if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
    if (t == "int" || t == "uint" || t == "float" || t == "int32" || t == "uint32" || t == "float32") return 4;
    if (t == "double" || t == "float64") return 8;
    return 0;
  };
  // OpenMesh's PLY reader loops forever on a header without end_header and guesses at lines it does
  // not know, so every header line is checked here: one of ply, format, comment, obj_info,
  // element NAME COUNT, property TYPE NAME, property list TYPE TYPE NAME, end_header.
  Lines lines(text);
  std::string line, format;
  std::vector<Element> elements;
  bool ended = false;
  auto bad_line = [&](const std::string& why) { fail(path, at_line(lines.number()) + why + " in the PLY header"); };
  while (lines.next(line)) {
    const auto t = tokens(line);
    if (lines.number() == 1) {
      if (t.size() != 1 || t[0] != "ply") fail(path, "not a PLY file (no 'ply' first line)");
      continue;
    }
    if (t.empty() || t[0] == "comment" || t[0] == "obj_info") continue;
    if (t[0] == "end_header") {
      ended = true;
      break;
    }
    if (t[0] == "format") {
      if (t.size() != 3 || (t[1] != "ascii" && t[1] != "binary_little_endian" && t[1] != "binary_big_endian") ||
          t[2] != "1.0")
        bad_line("an unknown format (not ascii, binary_little_endian or binary_big_endian 1.0)");
      format = t[1];
    } else if (t[0] == "element") {
      Element e;
      if (t.size() != 3 || !count_at_most(t[2], text.size(), e.count))
        bad_line("the element count '" + (t.size() > 2 ? t[2] : std::string()) +
                 "' is unreadable or more than the file's " + std::to_string(text.size()) + " bytes can hold;");
      e.name = t[1];
      elements.push_back(e);
    } else if (t[0] == "property") {
      if (elements.empty()) bad_line("a property before any element");
      Property p;
      if (t.size() == 5 && t[1] == "list") {
        p.bytes = type_bytes(t[2]);
        p.item_bytes = type_bytes(t[3]);
        p.name = t[4];
        if (p.bytes == 0 || p.item_bytes == 0) bad_line("an unknown property type");
      } else if (t.size() == 3) {
        p.bytes = type_bytes(t[1]);
        p.name = t[2];
        if (p.bytes == 0) bad_line("an unknown property type");
      } else {
        bad_line("a malformed property line");
      }
      elements.back().properties.push_back(p);
    } else {
      bad_line("an unknown keyword '" + t[0] + "'");
    }
  }
  if (format.empty() && ended) fail(path, "the PLY header has no format line");
  if (!ended) fail(path, "the PLY header has no end_header line");
  // The body starts after the end_header line.
  const std::uintmax_t body_bytes = lines.offset() >= text.size() ? 0 : text.size() - lines.offset();

  if (format != "ascii") {
    std::uintmax_t need = 0;
    for (const auto& e : elements) {
      std::uintmax_t per = 0;
      for (const auto& p : e.properties) per += p.bytes;  // a list takes at least its count
      if (per != 0 && e.count > (body_bytes - need) / per)
        fail(path, "the header claims " + std::to_string(e.count) + " " + e.name + " elements, more than the file's " +
                       std::to_string(body_bytes) + " bytes of data hold (truncated or damaged)");
      need += per * e.count;
    }
    return;
  }
  std::uintmax_t nv = 0;
  for (const auto& e : elements)
    if (e.name == "vertex") nv = e.count;
  for (const auto& e : elements) {
    const bool scalars_only =
        std::all_of(e.properties.begin(), e.properties.end(), [](const Property& p) { return p.item_bytes == 0; });
    const bool one_index_list = e.properties.size() == 1 && e.properties[0].item_bytes != 0 &&
                                (e.properties[0].name == "vertex_indices" || e.properties[0].name == "vertex_index");
    for (std::uintmax_t k = 0; k < e.count;) {
      if (!lines.next(line))
        fail(path, "the header claims " + std::to_string(e.count) + " " + e.name + " elements but the file ends after " +
                       std::to_string(k));
      const auto t = tokens(line);
      if (t.empty()) continue;
      if (e.name == "vertex" && scalars_only) {
        if (t.size() < e.properties.size() ||
            !std::all_of(t.begin(), t.begin() + static_cast<std::ptrdiff_t>(e.properties.size()), finite_number))
          fail(path, at_line(lines.number()) + "vertex " + std::to_string(k + 1) +
                         " has a non-finite or unreadable value (NaN or infinity)");
      } else if (e.name == "face" && one_index_list) {
        check_face_tokens(path, t, lines.number(), k, nv, /*extra_allowed=*/false);
      }
      ++k;
    }
  }
}

void check_stl(const fs::path& path, const std::string& text) {
  // OpenMesh takes a file as binary STL when its size is exactly that of its triangle count.
  if (text.size() >= 84) {
    std::uint32_t n = 0;
    std::memcpy(&n, text.data() + 80, 4);
    if (84 + 50 * static_cast<std::uintmax_t>(n) == text.size()) return;
  }
  Lines lines(text);
  std::string line;
  bool any_vertex = false;
  while (lines.next(line)) {
    const auto t = tokens(line);
    if (t.empty() || lower(t[0]) != "vertex") continue;
    any_vertex = true;
    if (t.size() != 4 || !finite_number(t[1]) || !finite_number(t[2]) || !finite_number(t[3]))
      fail(path, at_line(lines.number()) + "a vertex has a non-finite or unreadable coordinate (NaN or infinity)");
  }
  const std::string start = lower(text.substr(0, std::min<std::size_t>(text.size(), 80)));
  if (!any_vertex && start.find("solid") == std::string::npos)
    fail(path, "neither an ASCII STL (no 'solid', no vertex lines) nor a binary STL of the size its triangle count "
               "gives (truncated or damaged)");
}

void check_obj(const fs::path& path, const std::string& text) {
  // OpenMesh's OBJ reader asserts (aborting the process) on some corners it cannot resolve, so every
  // `f` line is checked first: corners "v", "v/vt", "v//vn" or "v/vt/vn", each index a non-zero
  // integer naming an element listed before (a negative one counts back from the last).
  Lines lines(text);
  std::string line;
  std::uintmax_t vertices = 0, texcoords = 0, normals = 0, faces = 0;
  while (lines.next(line)) {
    const auto t = tokens(line.substr(0, line.find('#')));
    if (t.empty()) continue;
    if (t[0] == "v") {
      ++vertices;
      const std::string vertex = at_line(lines.number()) + "vertex " + std::to_string(vertices);
      if (t.size() < 4) fail(path, vertex + " has fewer than 3 coordinates");
      for (int c = 1; c <= 3; ++c)
        if (const std::string why = coordinate_problem(t[c]); !why.empty()) fail(path, vertex + ": " + why);
    } else if (t[0] == "vt") {
      ++texcoords;
    } else if (t[0] == "vn") {
      ++normals;
    } else if (t[0] == "f") {
      ++faces;
      const std::string face = at_line(lines.number()) + "face " + std::to_string(faces);
      if (t.size() < 4) fail(path, face + " has fewer than 3 corners");
      std::vector<long long> corners;
      for (std::size_t c = 1; c < t.size(); ++c) {
        std::vector<std::string> parts(1);
        for (char ch : t[c]) {
          if (ch == '/') parts.emplace_back();
          else parts.back() += ch;
        }
        const std::uintmax_t counts[3] = {vertices, texcoords, normals};
        bool ok = parts.size() <= 3 && !parts[0].empty();
        long long resolved[3] = {0, 0, 0};
        for (std::size_t k = 0; ok && k < parts.size(); ++k) {
          if (k > 0 && parts[k].empty()) continue;
          long long index = 0;
          ok = integer(parts[k], index) && index != 0 && static_cast<std::uintmax_t>(std::llabs(index)) <= counts[k];
          resolved[k] = index < 0 ? static_cast<long long>(counts[k]) + 1 + index : index;
        }
        if (!ok)
          fail(path, face + " has the corner '" + t[c] + "', which does not name a vertex (and texture coordinate or "
                                                         "normal) listed before it");
        corners.push_back(resolved[0]);
      }
      std::sort(corners.begin(), corners.end());
      const auto repeated = std::adjacent_find(corners.begin(), corners.end());
      if (repeated != corners.end())
        fail(path, face + " uses vertex " + std::to_string(*repeated) + " twice (a degenerate face)");
    }
  }
}

void check_obj_counts(const fs::path& path, const std::string& text, std::size_t vertices_read, std::size_t faces_read) {
  Lines lines(text);
  std::string line;
  std::size_t vertex_lines = 0, face_lines = 0;
  while (lines.next(line)) {
    const auto t = tokens(line.substr(0, line.find('#')));
    if (t.empty()) continue;
    if (t[0] == "v") ++vertex_lines;
    if (t[0] == "f") ++face_lines;
  }
  if (vertex_lines != vertices_read)
    fail(path, std::to_string(vertex_lines) + " vertex lines but " + std::to_string(vertices_read) + " could be read");
  if (face_lines != faces_read)
    fail(path, std::to_string(face_lines) + " face lines but " + std::to_string(faces_read) + " could be read");
}

}  // namespace autodt::mesh_detail
