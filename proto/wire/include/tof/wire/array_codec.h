#pragma once
// Packing and unpacking of tof.v1.Array: dense row-major arrays carried as
// packed little-endian bytes with an explicit shape and dtype.
//
// Unpacking never trusts a length: the dtype must be the expected one, the
// rank must match when one is expected, every dimension must fit in an int,
// the shape product must not overflow, and product(shape) * itemsize must
// equal data.size() exactly. Errors are INVALID_ARGUMENT and name the field,
// e.g. "frame.samples: expected dtype FLOAT32, got UINT8".
//
// An array is "absent" when it has neither shape nor data (proto3 default);
// optional fields (calibration arrays) treat absent as empty.

#include <complex>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "tof/phasor_cube.h"
#include "tof/status.h"
#include "tof/v1/array.pb.h"

namespace tof::wire {

using Shape = std::vector<std::uint64_t>;

// Bytes per element of `dtype`; 0 for DTYPE_UNSPECIFIED or an unknown value.
std::size_t DTypeSize(v1::DType dtype);
// "FLOAT32", "COMPLEX128", ...; "UNSPECIFIED" or "DType(<n>)" otherwise.
std::string DTypeName(v1::DType dtype);

// True when the array carries neither shape nor data.
bool IsAbsent(const v1::Array& array);

// Validates dtype, rank (expected_rank < 0 accepts any rank) and byte size
// of `array` as described above, and returns its shape.
StatusOr<Shape> CheckArray(const v1::Array& array,
                           v1::DType expected_dtype,
                           int expected_rank,
                           std::string_view field);

// Checks that `shape` equals `expected` (same rank and dimensions); the error
// names the field and prints both shapes, e.g. "[2, 3] != [2, 4]".
Status CheckShape(const Shape& shape,
                  const Shape& expected,
                  std::string_view field);

// "[2, 3, 4]".
std::string ShapeToString(const Shape& shape);

// A decoded array: its shape and row-major values.
template <typename T>
struct TypedArray {
  Shape shape;
  std::vector<T> values;
};

StatusOr<TypedArray<float>> UnpackFloat32(const v1::Array& array,
                                          std::string_view field,
                                          int expected_rank = -1);
StatusOr<TypedArray<double>> UnpackFloat64(const v1::Array& array,
                                           std::string_view field,
                                           int expected_rank = -1);
StatusOr<TypedArray<std::uint8_t>> UnpackUint8(const v1::Array& array,
                                               std::string_view field,
                                               int expected_rank = -1);
StatusOr<TypedArray<std::uint16_t>> UnpackUint16(const v1::Array& array,
                                                 std::string_view field,
                                                 int expected_rank = -1);
StatusOr<TypedArray<std::int16_t>> UnpackInt16(const v1::Array& array,
                                               std::string_view field,
                                               int expected_rank = -1);
// A float64 vector of exactly `expected_size` entries (any size if < 0).
StatusOr<std::vector<double>> UnpackFloat64Vector(const v1::Array& array,
                                                  std::string_view field,
                                                  int expected_size = -1);
// complex128 [n]; n must equal expected_size when expected_size >= 0.
StatusOr<PhasorVector> UnpackPhasorVector(const v1::Array& array,
                                          std::string_view field,
                                          int expected_size = -1);
// complex128 [rows][cols] (row-major on the wire); dimensions checked when
// the expected ones are >= 0.
StatusOr<PhasorMatrix> UnpackPhasorMatrix(const v1::Array& array,
                                          std::string_view field,
                                          int expected_rows = -1,
                                          int expected_cols = -1);

// Packing: `shape` must describe exactly values.size() elements
// (INVALID_ARGUMENT otherwise; `out` is untouched on error).
Status PackFloat32(std::span<const float> values,
                   const Shape& shape,
                   v1::Array* out);
Status PackFloat64(std::span<const double> values,
                   const Shape& shape,
                   v1::Array* out);
Status PackUint8(std::span<const std::uint8_t> values,
                 const Shape& shape,
                 v1::Array* out);
Status PackUint16(std::span<const std::uint16_t> values,
                  const Shape& shape,
                  v1::Array* out);
Status PackInt16(std::span<const std::int16_t> values,
                 const Shape& shape,
                 v1::Array* out);
// complex128 [n].
void PackPhasorVector(const PhasorVector& values, v1::Array* out);
// complex128 [rows][cols], written row-major.
void PackPhasorMatrix(const PhasorMatrix& values, v1::Array* out);

}  // namespace tof::wire
