// The DataArrays of one VTK XML file, written inline as ASCII or as raw little-endian appended data.
//
// Binary layout (VTK XML "appended" format, header_type="UInt64"): every DataArray carries
// format="appended" and offset = where its block starts, counted from the byte after the '_' that
// opens <AppendedData encoding="raw">; a block is its byte count (UInt64) followed by the values.
#pragma once
#include <cstdint>
#include <fstream>
#include <string>

#include "demcal/dem/system.hpp"
#include "demcal/io/vtk_output.hpp"

namespace demcal::io::detail {

class VtkArrays {
public:
  VtkArrays(std::ofstream& out, VtkFormat format) : out_(out), format_(format) {}

  // The <VTKFile> start tag (with header_type in binary), then <PolyData>.
  void open_polydata();
  // n three-component Float64 tuples, value_of(i) → Vec3.
  template <class ValueOf>
  void vectors(const char* name, std::size_t n, ValueOf&& value_of) {
    begin(name, "Float64", 3);
    for (std::size_t i = 0; i < n; ++i) put_vector(value_of(i));
    end();
  }
  // n scalars of type T (double, std::int32_t or std::int64_t), value_of(i) → T.
  template <class T, class ValueOf>
  void scalars(const char* name, std::size_t n, ValueOf&& value_of) {
    begin(name, type_name<T>(), 1);
    for (std::size_t i = 0; i < n; ++i) put(static_cast<T>(value_of(i)));
    end();
  }
  // Closes the Piece and PolyData, writes the appended section (binary) and closes the file's tag.
  void close_polydata();

private:
  template <class T>
  static const char* type_name();
  void begin(const char* name, const char* type, int components);
  void end();
  void put_vector(const dem::Vec3& v);
  void put(double v);
  void put(std::int32_t v);
  void put(std::int64_t v);
  template <class T>
  void put_raw(T v);

  std::ofstream& out_;
  VtkFormat format_;
  std::string appended_;      // binary: every block so far
  std::size_t block_start_ = 0;  // binary: where the open array's block (its byte count) starts
};

template <>
inline const char* VtkArrays::type_name<double>() { return "Float64"; }
template <>
inline const char* VtkArrays::type_name<std::int32_t>() { return "Int32"; }
template <>
inline const char* VtkArrays::type_name<std::int64_t>() { return "Int64"; }

}  // namespace demcal::io::detail
