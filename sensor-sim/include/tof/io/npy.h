#pragma once
// Reading and writing NumPy .npy files (format versions 1.0, 2.0 and 3.0).
//
// Supported element types: float32 ('<f4'), float64 ('<f8'), uint8 ('|u1'),
// complex128 ('<c16'). Arrays are C order (fortran_order False) and
// little-endian; anything else is rejected with an error that names what was
// found (dtype descr, byte order, fortran order, shape, truncated data).
// Writing always produces version 1.0 (2.0 if the header would exceed 64 KiB).
//
// Shapes are lists of non-negative dimensions; a 0-d array (shape ()) holds
// one element. The element count is the product of the dimensions.

#include <complex>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "tof/status.h"

namespace tof::io {

enum class NpyDtype : std::uint8_t {
  kFloat32,     // '<f4'
  kFloat64,     // '<f8'
  kUint8,       // '|u1'
  kComplex128,  // '<c16' (pairs of float64: real, imaginary)
};

// "float32", "float64", "uint8", "complex128".
const char* NpyDtypeName(NpyDtype dtype);
// Bytes per element: 4, 8, 1, 16.
std::size_t NpyDtypeSize(NpyDtype dtype);

// An array read from (or to be written to) a .npy file. `bytes` holds the
// elements in C order, native little-endian layout, suitably aligned for any
// of the supported element types.
struct NpyArray {
  NpyDtype dtype = NpyDtype::kFloat32;
  std::vector<std::int64_t> shape;
  std::vector<std::byte> bytes;

  std::int64_t element_count() const;
  // Typed views. T must match dtype (float, double, std::uint8_t,
  // std::complex<double>); a mismatch is a programming error (asserted) -
  // check `dtype` first.
  template <typename T>
  std::span<const T> view() const {
    return {reinterpret_cast<const T*>(bytes.data()), bytes.size() / sizeof(T)};
  }
  template <typename T>
  std::span<T> mutable_view() {
    return {reinterpret_cast<T*>(bytes.data()), bytes.size() / sizeof(T)};
  }
};

// "(240, 320, 2000)" - for error messages.
std::string ShapeToString(std::span<const std::int64_t> shape);

// Parses the bytes of a whole .npy file. Errors (INVALID_ARGUMENT) name the
// problem: bad magic, unsupported version, malformed header dict, unsupported
// dtype descr (e.g. "'>f4' (big-endian)" or "'<i4'"), fortran_order True,
// negative or overflowing shape, data size not matching the shape.
StatusOr<NpyArray> ParseNpy(std::span<const std::byte> file_bytes);
// Reads and parses `path`. Errors also name the path (cannot open, read).
StatusOr<NpyArray> ReadNpy(const std::string& path);

// Serialises an array into .npy bytes. Errors: data size does not match
// shape x element size.
StatusOr<std::vector<std::byte>> SerializeNpy(
    NpyDtype dtype,
    std::span<const std::int64_t> shape,
    std::span<const std::byte> data);
// Just the header (magic, version, dict, padding) of a .npy file for
// `shape`: write it, then the C-order element bytes, to stream an array
// larger than memory (e.g. frame after frame). Errors: negative dimension.
StatusOr<std::vector<std::byte>> NpyHeader(NpyDtype dtype,
                                           std::span<const std::int64_t> shape);

// Writes `path` (created or truncated). Errors name the path.
Status WriteNpy(const std::string& path,
                NpyDtype dtype,
                std::span<const std::int64_t> shape,
                std::span<const std::byte> data);
Status WriteNpy(const std::string& path, const NpyArray& array);

// Typed convenience writers; `values.size()` must equal the shape's product.
Status WriteNpyFloat32(const std::string& path,
                       std::span<const std::int64_t> shape,
                       std::span<const float> values);
Status WriteNpyFloat64(const std::string& path,
                       std::span<const std::int64_t> shape,
                       std::span<const double> values);
Status WriteNpyUint8(const std::string& path,
                     std::span<const std::int64_t> shape,
                     std::span<const std::uint8_t> values);
Status WriteNpyComplex128(const std::string& path,
                          std::span<const std::int64_t> shape,
                          std::span<const std::complex<double>> values);

// The array's elements converted to double (float32, float64 and uint8 only;
// complex128 is an error naming the dtype).
StatusOr<std::vector<double>> NpyToFloat64(const NpyArray& array);

}  // namespace tof::io
