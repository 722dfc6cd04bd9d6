// VtkArrays: the DataArrays of a VTK XML PolyData file as ASCII text or raw appended binary.
#include "vtk_arrays.hpp"

#include <bit>
#include <cstring>
#include <fmt/format.h>

namespace demcal::io::detail {

static_assert(std::endian::native == std::endian::little, "the binary VTK writer declares LittleEndian and copies bytes as they are");

void VtkArrays::open_polydata() {
  // header_type (the width of each block's byte count) needs file version 1.0; the ASCII file stays
  // as it always was.
  out_ << "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" "
       << (format_ == VtkFormat::binary ? "version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\""
                                        : "version=\"0.1\" byte_order=\"LittleEndian\"")
       << ">\n  <PolyData>\n";
}

void VtkArrays::close_polydata() {
  out_ << "    </Piece>\n  </PolyData>\n";
  if (format_ == VtkFormat::binary) {
    out_ << "  <AppendedData encoding=\"raw\">\n   _";
    out_.write(appended_.data(), static_cast<std::streamsize>(appended_.size()));
    out_ << "\n  </AppendedData>\n";
  }
  out_ << "</VTKFile>\n";
}

void VtkArrays::begin(const char* name, const char* type, int components) {
  const std::string count = components > 1 ? fmt::format(" NumberOfComponents=\"{}\"", components) : "";
  if (format_ == VtkFormat::ascii) {
    out_ << fmt::format("        <DataArray type=\"{}\" Name=\"{}\"{} format=\"ascii\">\n", type, name, count);
    return;
  }
  out_ << fmt::format("        <DataArray type=\"{}\" Name=\"{}\"{} format=\"appended\" offset=\"{}\"/>\n", type, name,
                      count, appended_.size());
  block_start_ = appended_.size();
  put_raw(std::uint64_t{0});  // the byte count, filled in by end()
}

void VtkArrays::end() {
  if (format_ == VtkFormat::ascii) {
    out_ << "        </DataArray>\n";
    return;
  }
  const std::uint64_t bytes = appended_.size() - block_start_ - sizeof(std::uint64_t);
  std::memcpy(appended_.data() + block_start_, &bytes, sizeof bytes);
}

template <class T>
void VtkArrays::put_raw(T v) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &v, sizeof(T));
  appended_.append(bytes, sizeof(T));
}

// 17 significant digits keep the doubles exact on a round trip.
void VtkArrays::put_vector(const dem::Vec3& v) {
  if (format_ == VtkFormat::ascii) {
    out_ << fmt::format("          {:.17g} {:.17g} {:.17g}\n", v.x(), v.y(), v.z());
    return;
  }
  for (int c = 0; c < 3; ++c) put_raw(v[c]);
}

void VtkArrays::put(double v) {
  if (format_ == VtkFormat::ascii) out_ << fmt::format("          {:.17g}\n", v);
  else put_raw(v);
}

void VtkArrays::put(std::int32_t v) {
  if (format_ == VtkFormat::ascii) out_ << fmt::format("          {}\n", v);
  else put_raw(v);
}

void VtkArrays::put(std::int64_t v) {
  if (format_ == VtkFormat::ascii) out_ << fmt::format("          {}\n", v);
  else put_raw(v);
}

}  // namespace demcal::io::detail
