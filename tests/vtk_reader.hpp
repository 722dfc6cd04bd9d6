// A small reader of the VTK XML files demcal writes (ASCII inline or raw appended binary), for tests.
#pragma once
#include <bit>
#include <cstdint>
#include <cstring>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace test_support {

// One DataArray as stored: its name, type and values, each value's 64 bits as written (a Float64
// as its bit pattern, an integer widened to 64 bits), so that comparisons are bit-exact.
struct VtkArray {
  std::string name, type;
  int components = 1;
  std::vector<std::uint64_t> bits;
  double number(std::size_t k) const {
    return type == "Float64" ? std::bit_cast<double>(bits[k]) : static_cast<double>(std::bit_cast<std::int64_t>(bits[k]));
  }
};

namespace vtk_detail {
// The value of attribute `key` in the tag text, or "" if it has none.
inline std::string attribute(const std::string& tag, const std::string& key) {
  const auto at = tag.find(" " + key + "=\"");
  if (at == std::string::npos) return "";
  const auto start = at + key.size() + 3;
  return tag.substr(start, tag.find('"', start) - start);
}
inline std::uint64_t parse_ascii(const std::string& word, const std::string& type) {
  if (type == "Float64") return std::bit_cast<std::uint64_t>(std::stod(word));
  return std::bit_cast<std::uint64_t>(static_cast<std::int64_t>(std::stoll(word)));
}
}  // namespace vtk_detail

// Every DataArray of the file's text, in file order. Throws std::runtime_error on a malformed file.
inline std::vector<VtkArray> read_vtk_arrays(const std::string& file) {
  using namespace vtk_detail;
  const auto appended_tag = file.find("<AppendedData encoding=\"raw\">");
  const std::size_t header_end = appended_tag == std::string::npos ? file.size() : appended_tag;
  const std::size_t data = appended_tag == std::string::npos ? 0 : file.find('_', appended_tag) + 1;
  std::vector<VtkArray> arrays;
  for (auto at = file.find("<DataArray", 0); at < header_end; at = file.find("<DataArray", at + 1)) {
    const std::string tag = file.substr(at, file.find('>', at) - at + 1);
    VtkArray a{attribute(tag, "Name"), attribute(tag, "type")};
    if (const std::string c = attribute(tag, "NumberOfComponents"); !c.empty()) a.components = std::stoi(c);
    const std::string format = attribute(tag, "format");
    if (format == "ascii") {
      const auto body = at + tag.size();
      std::istringstream in(file.substr(body, file.find("</DataArray>", body) - body));
      for (std::string word; in >> word;) a.bits.push_back(parse_ascii(word, a.type));
    } else if (format == "appended") {
      if (appended_tag == std::string::npos) throw std::runtime_error("appended DataArray without <AppendedData>");
      const std::size_t block = data + std::stoull(attribute(tag, "offset"));
      std::uint64_t bytes = 0;
      std::memcpy(&bytes, file.data() + block, sizeof bytes);
      const std::size_t width = a.type == "Int32" ? 4 : 8;
      if (block + 8 + bytes > file.size() || bytes % width != 0) throw std::runtime_error("block of " + a.name + " out of the file");
      for (std::size_t k = 0; k < bytes / width; ++k) {
        const char* p = file.data() + block + 8 + k * width;
        if (width == 4) {
          std::int32_t v;
          std::memcpy(&v, p, 4);
          a.bits.push_back(std::bit_cast<std::uint64_t>(static_cast<std::int64_t>(v)));
        } else {
          std::uint64_t v;
          std::memcpy(&v, p, 8);
          a.bits.push_back(v);
        }
      }
    } else {
      throw std::runtime_error("DataArray " + a.name + " of format '" + format + "'");
    }
    arrays.push_back(std::move(a));
  }
  return arrays;
}

// The array called `name` (the first one if several share it).
inline const VtkArray& vtk_array(const std::vector<VtkArray>& arrays, const std::string& name) {
  for (const auto& a : arrays)
    if (a.name == name) return a;
  throw std::runtime_error("no DataArray " + name);
}

}  // namespace test_support
