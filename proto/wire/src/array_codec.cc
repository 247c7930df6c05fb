#include "tof/wire/array_codec.h"

#include <bit>
#include <climits>
#include <cstring>

namespace tof::wire {
namespace {

// Wire order is little-endian; on a big-endian host every element is
// byte-swapped on the way in and out.
constexpr bool kHostIsLittleEndian = std::endian::native == std::endian::little;

void ReverseEachElement(char* bytes, std::size_t count, std::size_t itemsize) {
  for (std::size_t i = 0; i < count; ++i) {
    char* e = bytes + i * itemsize;
    for (std::size_t a = 0, b = itemsize - 1; a < b; ++a, --b) {
      std::swap(e[a], e[b]);
    }
  }
}

// Copies `count` elements of `itemsize` bytes from wire to host order.
void CopyFromWire(const std::string& data,
                  void* dst,
                  std::size_t count,
                  std::size_t itemsize) {
  if (count == 0) return;
  std::memcpy(dst, data.data(), count * itemsize);
  if constexpr (!kHostIsLittleEndian) {
    ReverseEachElement(static_cast<char*>(dst), count, itemsize);
  }
}

void CopyToWire(const void* src,
                std::size_t count,
                std::size_t itemsize,
                std::string* data) {
  data->resize(count * itemsize);
  if (count == 0) return;
  std::memcpy(data->data(), src, count * itemsize);
  if constexpr (!kHostIsLittleEndian) {
    ReverseEachElement(data->data(), count, itemsize);
  }
}

// Product of the dimensions, or false on overflow.
bool ShapeProduct(const Shape& shape, std::uint64_t* product) {
  std::uint64_t p = 1;
  for (std::uint64_t d : shape) {
    if (__builtin_mul_overflow(p, d, &p)) return false;
  }
  *product = p;
  return true;
}

std::string Prefix(std::string_view field) { return std::string(field) + ": "; }

template <typename T>
Status PackScalar(std::span<const T> values,
                  const Shape& shape,
                  v1::DType dtype,
                  v1::Array* out) {
  std::uint64_t product = 0;
  if (!ShapeProduct(shape, &product) || product != values.size()) {
    return InvalidArgument("pack: shape " + ShapeToString(shape) +
                           " does not describe " +
                           std::to_string(values.size()) + " elements");
  }
  out->Clear();
  for (std::uint64_t d : shape) out->add_shape(d);
  out->set_dtype(dtype);
  CopyToWire(values.data(), values.size(), sizeof(T), out->mutable_data());
  return Status::Ok();
}

template <typename T>
StatusOr<TypedArray<T>> UnpackScalar(const v1::Array& array,
                                     v1::DType dtype,
                                     std::string_view field,
                                     int expected_rank) {
  StatusOr<Shape> shape = CheckArray(array, dtype, expected_rank, field);
  if (!shape.ok()) return shape.status();
  TypedArray<T> result;
  const std::size_t count = array.data().size() / sizeof(T);
  result.values.resize(count);
  CopyFromWire(array.data(), result.values.data(), count, sizeof(T));
  result.shape = std::move(shape).value();
  return result;
}

}  // namespace

std::size_t DTypeSize(v1::DType dtype) {
  switch (dtype) {
    case v1::DTYPE_FLOAT32:
      return 4;
    case v1::DTYPE_FLOAT64:
      return 8;
    case v1::DTYPE_UINT8:
      return 1;
    case v1::DTYPE_UINT16:
    case v1::DTYPE_INT16:
      return 2;
    case v1::DTYPE_INT32:
      return 4;
    case v1::DTYPE_COMPLEX128:
      return 16;
    default:
      return 0;
  }
}

std::string DTypeName(v1::DType dtype) {
  if (!v1::DType_IsValid(dtype)) {
    return "DType(" + std::to_string(static_cast<int>(dtype)) + ")";
  }
  const std::string& name = v1::DType_Name(dtype);
  constexpr std::string_view kPrefix = "DTYPE_";
  return name.rfind(kPrefix, 0) == 0 ? name.substr(kPrefix.size()) : name;
}

bool IsAbsent(const v1::Array& array) {
  return array.shape_size() == 0 && array.data().empty();
}

std::string ShapeToString(const Shape& shape) {
  std::string s = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i) s += ", ";
    s += std::to_string(shape[i]);
  }
  return s + "]";
}

StatusOr<Shape> CheckArray(const v1::Array& array,
                           v1::DType expected_dtype,
                           int expected_rank,
                           std::string_view field) {
  if (array.dtype() != expected_dtype) {
    return InvalidArgument(Prefix(field) + "expected dtype " +
                           DTypeName(expected_dtype) + ", got " +
                           DTypeName(array.dtype()));
  }
  if (expected_rank >= 0 && array.shape_size() != expected_rank) {
    return InvalidArgument(Prefix(field) + "expected rank " +
                           std::to_string(expected_rank) + ", got rank " +
                           std::to_string(array.shape_size()));
  }
  Shape shape(array.shape().begin(), array.shape().end());
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (shape[i] > static_cast<std::uint64_t>(INT_MAX)) {
      return InvalidArgument(Prefix(field) + "dimension " + std::to_string(i) +
                             " = " + std::to_string(shape[i]) +
                             " is too large");
    }
  }
  std::uint64_t count = 0;
  std::uint64_t bytes = 0;
  const std::size_t itemsize = DTypeSize(expected_dtype);
  if (!ShapeProduct(shape, &count) ||
      __builtin_mul_overflow(count, itemsize, &bytes)) {
    return InvalidArgument(Prefix(field) + "shape " + ShapeToString(shape) +
                           " overflows");
  }
  if (bytes != array.data().size()) {
    return InvalidArgument(Prefix(field) + "shape " + ShapeToString(shape) +
                           " of " + DTypeName(expected_dtype) + " needs " +
                           std::to_string(bytes) + " bytes, got " +
                           std::to_string(array.data().size()));
  }
  return shape;
}

Status CheckShape(const Shape& shape,
                  const Shape& expected,
                  std::string_view field) {
  if (shape != expected) {
    return InvalidArgument(Prefix(field) + "shape " + ShapeToString(shape) +
                           " != expected " + ShapeToString(expected));
  }
  return Status::Ok();
}

StatusOr<TypedArray<float>> UnpackFloat32(const v1::Array& array,
                                          std::string_view field,
                                          int expected_rank) {
  return UnpackScalar<float>(array, v1::DTYPE_FLOAT32, field, expected_rank);
}

StatusOr<TypedArray<double>> UnpackFloat64(const v1::Array& array,
                                           std::string_view field,
                                           int expected_rank) {
  return UnpackScalar<double>(array, v1::DTYPE_FLOAT64, field, expected_rank);
}

StatusOr<TypedArray<std::uint8_t>> UnpackUint8(const v1::Array& array,
                                               std::string_view field,
                                               int expected_rank) {
  return UnpackScalar<std::uint8_t>(
      array, v1::DTYPE_UINT8, field, expected_rank);
}

StatusOr<TypedArray<std::uint16_t>> UnpackUint16(const v1::Array& array,
                                                 std::string_view field,
                                                 int expected_rank) {
  return UnpackScalar<std::uint16_t>(
      array, v1::DTYPE_UINT16, field, expected_rank);
}

StatusOr<TypedArray<std::int16_t>> UnpackInt16(const v1::Array& array,
                                               std::string_view field,
                                               int expected_rank) {
  return UnpackScalar<std::int16_t>(
      array, v1::DTYPE_INT16, field, expected_rank);
}

StatusOr<std::vector<double>> UnpackFloat64Vector(const v1::Array& array,
                                                  std::string_view field,
                                                  int expected_size) {
  StatusOr<TypedArray<double>> a = UnpackFloat64(array, field, 1);
  if (!a.ok()) return a.status();
  if (expected_size >= 0 &&
      a->shape[0] != static_cast<std::uint64_t>(expected_size)) {
    return InvalidArgument(Prefix(field) + "expected " +
                           std::to_string(expected_size) + " entries, got " +
                           std::to_string(a->shape[0]));
  }
  return std::move(a->values);
}

StatusOr<PhasorVector> UnpackPhasorVector(const v1::Array& array,
                                          std::string_view field,
                                          int expected_size) {
  StatusOr<Shape> shape = CheckArray(array, v1::DTYPE_COMPLEX128, 1, field);
  if (!shape.ok()) return shape.status();
  const auto n = static_cast<Eigen::Index>((*shape)[0]);
  if (expected_size >= 0 && n != expected_size) {
    return InvalidArgument(Prefix(field) + "expected " +
                           std::to_string(expected_size) + " entries, got " +
                           std::to_string(n));
  }
  PhasorVector v(n);
  static_assert(sizeof(Complex) == 16);
  // std::complex<double> is layout-compatible with double[2].
  CopyFromWire(
      array.data(), v.data(), static_cast<std::size_t>(n) * 2, sizeof(double));
  return v;
}

StatusOr<PhasorMatrix> UnpackPhasorMatrix(const v1::Array& array,
                                          std::string_view field,
                                          int expected_rows,
                                          int expected_cols) {
  StatusOr<Shape> shape = CheckArray(array, v1::DTYPE_COMPLEX128, 2, field);
  if (!shape.ok()) return shape.status();
  const auto rows = static_cast<Eigen::Index>((*shape)[0]);
  const auto cols = static_cast<Eigen::Index>((*shape)[1]);
  if ((expected_rows >= 0 && rows != expected_rows) ||
      (expected_cols >= 0 && cols != expected_cols)) {
    return InvalidArgument(
        Prefix(field) + "expected shape [" +
        (expected_rows >= 0 ? std::to_string(expected_rows) : "*") + ", " +
        (expected_cols >= 0 ? std::to_string(expected_cols) : "*") + "], got " +
        ShapeToString(*shape));
  }
  using RowMajor =
      Eigen::Matrix<Complex, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  RowMajor m(rows, cols);
  CopyFromWire(
      array.data(),
      m.data(),
      static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols) * 2,
      sizeof(double));
  return PhasorMatrix(m);
}

Status PackFloat32(std::span<const float> values,
                   const Shape& shape,
                   v1::Array* out) {
  return PackScalar(values, shape, v1::DTYPE_FLOAT32, out);
}

Status PackFloat64(std::span<const double> values,
                   const Shape& shape,
                   v1::Array* out) {
  return PackScalar(values, shape, v1::DTYPE_FLOAT64, out);
}

Status PackUint8(std::span<const std::uint8_t> values,
                 const Shape& shape,
                 v1::Array* out) {
  return PackScalar(values, shape, v1::DTYPE_UINT8, out);
}

Status PackUint16(std::span<const std::uint16_t> values,
                  const Shape& shape,
                  v1::Array* out) {
  return PackScalar(values, shape, v1::DTYPE_UINT16, out);
}

Status PackInt16(std::span<const std::int16_t> values,
                 const Shape& shape,
                 v1::Array* out) {
  return PackScalar(values, shape, v1::DTYPE_INT16, out);
}

void PackPhasorVector(const PhasorVector& values, v1::Array* out) {
  out->Clear();
  out->add_shape(static_cast<std::uint64_t>(values.size()));
  out->set_dtype(v1::DTYPE_COMPLEX128);
  CopyToWire(values.data(),
             static_cast<std::size_t>(values.size()) * 2,
             sizeof(double),
             out->mutable_data());
}

void PackPhasorMatrix(const PhasorMatrix& values, v1::Array* out) {
  using RowMajor =
      Eigen::Matrix<Complex, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const RowMajor m = values;
  out->Clear();
  out->add_shape(static_cast<std::uint64_t>(m.rows()));
  out->add_shape(static_cast<std::uint64_t>(m.cols()));
  out->set_dtype(v1::DTYPE_COMPLEX128);
  CopyToWire(m.data(),
             static_cast<std::size_t>(m.size()) * 2,
             sizeof(double),
             out->mutable_data());
}

}  // namespace tof::wire
