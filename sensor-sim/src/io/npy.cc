#include "tof/io/npy.h"

#include <algorithm>
#include <bit>
#include <cctype>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

namespace tof::io {
namespace {

static_assert(std::endian::native == std::endian::little,
              ".npy I/O assumes a little-endian host");

constexpr char kMagic[] = "\x93NUMPY";
constexpr std::size_t kMagicSize = 6;
// Header blocks are padded so the data starts on a multiple of this.
constexpr std::size_t kHeaderAlignment = 64;

const char* Descr(NpyDtype dtype) {
  switch (dtype) {
    case NpyDtype::kFloat32:
      return "<f4";
    case NpyDtype::kFloat64:
      return "<f8";
    case NpyDtype::kUint8:
      return "|u1";
    case NpyDtype::kComplex128:
      return "<c16";
  }
  return "?";
}

// Parses a Python literal string '...' or "..." at s[*pos].
bool ParseQuoted(const std::string& s, std::size_t* pos, std::string* out) {
  if (*pos >= s.size() || (s[*pos] != '\'' && s[*pos] != '"')) return false;
  const char quote = s[*pos];
  const std::size_t end = s.find(quote, *pos + 1);
  if (end == std::string::npos) return false;
  *out = s.substr(*pos + 1, end - *pos - 1);
  *pos = end + 1;
  return true;
}

void SkipSpace(const std::string& s, std::size_t* pos) {
  while (*pos < s.size() && std::isspace(static_cast<unsigned char>(s[*pos]))) {
    ++*pos;
  }
}

struct Header {
  std::string descr;
  bool fortran_order = false;
  bool has_descr = false, has_order = false, has_shape = false;
  std::vector<std::int64_t> shape;
};

// Parses the header dict: {'descr': '<f4', 'fortran_order': False,
// 'shape': (3, 4), }
Status ParseHeaderDict(const std::string& text, Header* header) {
  std::size_t pos = 0;
  SkipSpace(text, &pos);
  if (pos >= text.size() || text[pos] != '{') {
    return InvalidArgument(".npy header is not a dict: '" + text + "'");
  }
  ++pos;
  while (true) {
    SkipSpace(text, &pos);
    if (pos < text.size() && text[pos] == '}') break;
    std::string key;
    if (!ParseQuoted(text, &pos, &key)) {
      return InvalidArgument(".npy header: expected a quoted key at offset " +
                             std::to_string(pos) + " in '" + text + "'");
    }
    SkipSpace(text, &pos);
    if (pos >= text.size() || text[pos] != ':') {
      return InvalidArgument(".npy header: missing ':' after key '" + key +
                             "'");
    }
    ++pos;
    SkipSpace(text, &pos);
    if (key == "descr") {
      if (!ParseQuoted(text, &pos, &header->descr)) {
        return InvalidArgument(
            ".npy header: 'descr' is not a simple type string (structured "
            "dtypes are not supported)");
      }
      header->has_descr = true;
    } else if (key == "fortran_order") {
      if (text.compare(pos, 4, "True") == 0) {
        header->fortran_order = true;
        pos += 4;
      } else if (text.compare(pos, 5, "False") == 0) {
        header->fortran_order = false;
        pos += 5;
      } else {
        return InvalidArgument(
            ".npy header: 'fortran_order' must be True or False");
      }
      header->has_order = true;
    } else if (key == "shape") {
      if (pos >= text.size() || text[pos] != '(') {
        return InvalidArgument(".npy header: 'shape' is not a tuple");
      }
      ++pos;
      header->shape.clear();
      while (true) {
        SkipSpace(text, &pos);
        if (pos < text.size() && text[pos] == ')') {
          ++pos;
          break;
        }
        if (pos < text.size() && text[pos] == '-') {
          return InvalidArgument(".npy header: negative dimension in shape");
        }
        if (pos >= text.size() ||
            !std::isdigit(static_cast<unsigned char>(text[pos]))) {
          return InvalidArgument(".npy header: malformed shape tuple in '" +
                                 text + "'");
        }
        std::int64_t value = 0;
        while (pos < text.size() &&
               std::isdigit(static_cast<unsigned char>(text[pos]))) {
          const int digit = text[pos] - '0';
          if (value > (std::numeric_limits<std::int64_t>::max() - digit) / 10) {
            return InvalidArgument(".npy header: dimension overflows int64");
          }
          value = value * 10 + digit;
          ++pos;
        }
        header->shape.push_back(value);
        SkipSpace(text, &pos);
        if (pos < text.size() && text[pos] == ',') ++pos;
      }
      header->has_shape = true;
    } else {
      return InvalidArgument(".npy header: unknown key '" + key + "'");
    }
    SkipSpace(text, &pos);
    if (pos < text.size() && text[pos] == ',') {
      ++pos;
      continue;
    }
    SkipSpace(text, &pos);
    if (pos < text.size() && text[pos] == '}') break;
    return InvalidArgument(".npy header: expected ',' or '}' at offset " +
                           std::to_string(pos));
  }
  if (!header->has_descr || !header->has_order || !header->has_shape) {
    return InvalidArgument(
        ".npy header lacks one of 'descr', 'fortran_order', 'shape'");
  }
  return Status::Ok();
}

StatusOr<NpyDtype> DtypeFromDescr(const std::string& descr) {
  if (descr == "<f4") return NpyDtype::kFloat32;
  if (descr == "<f8") return NpyDtype::kFloat64;
  if (descr == "|u1" || descr == "<u1" || descr == "u1")
    return NpyDtype::kUint8;
  if (descr == "<c16") return NpyDtype::kComplex128;
  std::string why;
  if (!descr.empty() && descr[0] == '>') why = " (big-endian)";
  return InvalidArgument("unsupported .npy dtype '" + descr + "'" + why +
                         "; supported: '<f4' (float32), '<f8' (float64), "
                         "'|u1' (uint8), '<c16' (complex128)");
}

// Header bytes for `shape` followed by `data_bytes` zero bytes of room.
std::vector<std::byte> BuildHeader(NpyDtype dtype,
                                   std::span<const std::int64_t> shape,
                                   std::size_t data_bytes) {
  std::string dict =
      "{'descr': '" + std::string(Descr(dtype)) +
      "', 'fortran_order': False, 'shape': " + ShapeToString(shape) + ", }";
  // Version 1.0 keeps the header length in 2 bytes.
  int major = 1;
  std::size_t prefix = 10;
  std::size_t total = prefix + dict.size() + 1;
  std::size_t padded =
      (total + kHeaderAlignment - 1) / kHeaderAlignment * kHeaderAlignment;
  if (padded - prefix > 0xFFFF) {
    major = 2;
    prefix = 12;
    total = prefix + dict.size() + 1;
    padded =
        (total + kHeaderAlignment - 1) / kHeaderAlignment * kHeaderAlignment;
  }
  dict.append(padded - total, ' ');
  dict.push_back('\n');
  const std::size_t header_len = dict.size();
  std::vector<std::byte> out(prefix + header_len + data_bytes);
  std::memcpy(out.data(), kMagic, kMagicSize);
  out[6] = static_cast<std::byte>(major);
  out[7] = std::byte{0};
  for (std::size_t i = 0; i < prefix - 8; ++i) {
    out[8 + i] = static_cast<std::byte>((header_len >> (8 * i)) & 0xFF);
  }
  std::memcpy(out.data() + prefix, dict.data(), header_len);
  return out;
}

}  // namespace

const char* NpyDtypeName(NpyDtype dtype) {
  switch (dtype) {
    case NpyDtype::kFloat32:
      return "float32";
    case NpyDtype::kFloat64:
      return "float64";
    case NpyDtype::kUint8:
      return "uint8";
    case NpyDtype::kComplex128:
      return "complex128";
  }
  return "unknown";
}

std::size_t NpyDtypeSize(NpyDtype dtype) {
  switch (dtype) {
    case NpyDtype::kFloat32:
      return 4;
    case NpyDtype::kFloat64:
      return 8;
    case NpyDtype::kUint8:
      return 1;
    case NpyDtype::kComplex128:
      return 16;
  }
  return 0;
}

std::int64_t NpyArray::element_count() const {
  // An empty dimension makes the array empty, whatever the others are
  // (ParseNpy bounds the product of the dimensions only when none is 0).
  for (std::int64_t d : shape) {
    if (d == 0) return 0;
  }
  std::int64_t n = 1;
  for (std::int64_t d : shape) n *= d;
  return n;
}

std::string ShapeToString(std::span<const std::int64_t> shape) {
  std::ostringstream out;
  out << '(';
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i) out << ", ";
    out << shape[i];
  }
  if (shape.size() == 1) out << ',';
  out << ')';
  return out.str();
}

StatusOr<NpyArray> ParseNpy(std::span<const std::byte> file) {
  if (file.size() < kMagicSize + 4 ||
      std::memcmp(file.data(), kMagic, kMagicSize) != 0) {
    return InvalidArgument("not a .npy file (missing the \\x93NUMPY magic)");
  }
  const auto major = static_cast<unsigned>(file[6]);
  const auto minor = static_cast<unsigned>(file[7]);
  std::size_t header_len = 0;
  std::size_t prefix = 0;
  if (major == 1) {
    header_len = static_cast<std::size_t>(file[8]) |
                 (static_cast<std::size_t>(file[9]) << 8);
    prefix = 10;
  } else if (major == 2 || major == 3) {
    if (file.size() < 12)
      return InvalidArgument(".npy file truncated in header");
    header_len = 0;
    for (int i = 0; i < 4; ++i) {
      header_len |= static_cast<std::size_t>(file[8 + i]) << (8 * i);
    }
    prefix = 12;
  } else {
    return InvalidArgument("unsupported .npy format version " +
                           std::to_string(major) + "." + std::to_string(minor) +
                           " (1.0, 2.0 and 3.0 are supported)");
  }
  if (file.size() < prefix + header_len) {
    return InvalidArgument(
        ".npy file truncated: header says " + std::to_string(header_len) +
        " header bytes, file has " + std::to_string(file.size() - prefix));
  }
  const std::string text(reinterpret_cast<const char*>(file.data()) + prefix,
                         header_len);
  Header header;
  TOF_RETURN_IF_ERROR(ParseHeaderDict(text, &header));
  StatusOr<NpyDtype> dtype = DtypeFromDescr(header.descr);
  if (!dtype.ok()) return dtype.status();
  if (header.fortran_order) {
    return InvalidArgument(
        ".npy array is in Fortran order (fortran_order True); only C order is "
        "supported (save with np.ascontiguousarray)");
  }
  NpyArray array;
  array.dtype = *dtype;
  array.shape = header.shape;
  const std::size_t element_size = NpyDtypeSize(array.dtype);
  std::size_t count = 1;
  for (std::int64_t d : array.shape) {
    const auto ud = static_cast<std::size_t>(d);
    // The element count must fit element_count()'s int64 and the byte
    // count a size_t.
    constexpr auto kMaxBytes =
        static_cast<std::size_t>(std::numeric_limits<std::int64_t>::max());
    if (ud != 0 && count > kMaxBytes / element_size / ud) {
      return InvalidArgument(".npy shape " + ShapeToString(array.shape) +
                             " is too large");
    }
    count *= ud;
  }
  const std::size_t data_bytes = count * element_size;
  const std::size_t available = file.size() - prefix - header_len;
  if (available != data_bytes) {
    return InvalidArgument(
        ".npy data size mismatch: shape " + ShapeToString(array.shape) +
        " of " + NpyDtypeName(array.dtype) + " needs " +
        std::to_string(data_bytes) + " bytes, file has " +
        std::to_string(available) +
        (available < data_bytes ? " (truncated)" : " (trailing bytes)"));
  }
  array.bytes.assign(file.begin() + prefix + header_len, file.end());
  return array;
}

StatusOr<NpyArray> ReadNpy(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return InvalidArgument("cannot open .npy file '" + path + "'");
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) return InvalidArgument("cannot read .npy file '" + path + "'");
  in.seekg(0, std::ios::beg);
  std::vector<std::byte> bytes(static_cast<std::size_t>(size));
  in.read(reinterpret_cast<char*>(bytes.data()), size);
  if (!in) return InvalidArgument("cannot read .npy file '" + path + "'");
  StatusOr<NpyArray> array = ParseNpy(bytes);
  if (!array.ok()) {
    return Status(array.status().code(),
                  "'" + path + "': " + array.status().message());
  }
  return array;
}

StatusOr<std::vector<std::byte>> NpyHeader(
    NpyDtype dtype, std::span<const std::int64_t> shape) {
  for (std::int64_t d : shape) {
    if (d < 0) {
      return InvalidArgument("negative dimension in shape " +
                             ShapeToString(shape));
    }
  }
  return BuildHeader(dtype, shape, 0);
}

StatusOr<std::vector<std::byte>> SerializeNpy(
    NpyDtype dtype,
    std::span<const std::int64_t> shape,
    std::span<const std::byte> data) {
  std::size_t count = 1;
  for (std::int64_t d : shape) {
    if (d < 0) {
      return InvalidArgument("negative dimension in shape " +
                             ShapeToString(shape));
    }
    count *= static_cast<std::size_t>(d);
  }
  if (count * NpyDtypeSize(dtype) != data.size()) {
    return InvalidArgument("array data of " + std::to_string(data.size()) +
                           " bytes does not match shape " +
                           ShapeToString(shape) + " of " + NpyDtypeName(dtype));
  }
  std::vector<std::byte> out = BuildHeader(dtype, shape, data.size());
  if (!data.empty()) {
    std::memcpy(
        out.data() + out.size() - data.size(), data.data(), data.size());
  }
  return out;
}

Status WriteNpy(const std::string& path,
                NpyDtype dtype,
                std::span<const std::int64_t> shape,
                std::span<const std::byte> data) {
  StatusOr<std::vector<std::byte>> bytes = SerializeNpy(dtype, shape, data);
  if (!bytes.ok()) {
    return Status(bytes.status().code(),
                  "'" + path + "': " + bytes.status().message());
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return InvalidArgument("cannot create .npy file '" + path + "'");
  out.write(reinterpret_cast<const char*>(bytes->data()),
            static_cast<std::streamsize>(bytes->size()));
  out.close();
  if (!out) return InvalidArgument("cannot write .npy file '" + path + "'");
  return Status::Ok();
}

Status WriteNpy(const std::string& path, const NpyArray& array) {
  return WriteNpy(path, array.dtype, array.shape, array.bytes);
}

Status WriteNpyFloat32(const std::string& path,
                       std::span<const std::int64_t> shape,
                       std::span<const float> values) {
  return WriteNpy(path, NpyDtype::kFloat32, shape, std::as_bytes(values));
}
Status WriteNpyFloat64(const std::string& path,
                       std::span<const std::int64_t> shape,
                       std::span<const double> values) {
  return WriteNpy(path, NpyDtype::kFloat64, shape, std::as_bytes(values));
}
Status WriteNpyUint8(const std::string& path,
                     std::span<const std::int64_t> shape,
                     std::span<const std::uint8_t> values) {
  return WriteNpy(path, NpyDtype::kUint8, shape, std::as_bytes(values));
}
Status WriteNpyComplex128(const std::string& path,
                          std::span<const std::int64_t> shape,
                          std::span<const std::complex<double>> values) {
  return WriteNpy(path, NpyDtype::kComplex128, shape, std::as_bytes(values));
}

StatusOr<std::vector<double>> NpyToFloat64(const NpyArray& array) {
  std::vector<double> out;
  switch (array.dtype) {
    case NpyDtype::kFloat32: {
      auto v = array.view<float>();
      out.assign(v.begin(), v.end());
      return out;
    }
    case NpyDtype::kFloat64: {
      auto v = array.view<double>();
      out.assign(v.begin(), v.end());
      return out;
    }
    case NpyDtype::kUint8: {
      auto v = array.view<std::uint8_t>();
      out.assign(v.begin(), v.end());
      return out;
    }
    case NpyDtype::kComplex128:
      break;
  }
  return InvalidArgument(std::string("cannot convert .npy dtype ") +
                         NpyDtypeName(array.dtype) + " to float64");
}

}  // namespace tof::io
