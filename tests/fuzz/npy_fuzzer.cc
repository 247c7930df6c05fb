// Fuzz target npy: the .npy reader of tof_io (ground truth for
// `tof-client replay --truth`, sweep files of `tof-client calib build`,
// transient cubes of tof-sim).
//
// Input: the bytes of a .npy file, parsed by io::ParseNpy (what ReadNpy
// does after reading the file). Aborts if an array that parsed does not
// serialise and parse back to the same dtype, shape and bytes, or if
// NpyToFloat64 fails on a real dtype.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "fuzz_input.h"
#include "tof/io/npy.h"

namespace {

[[noreturn]] void Fail(const std::string& what) {
  tof::fuzz::FuzzFailure("npy_fuzzer", what);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,
                                      std::size_t size) {
  tof::StatusOr<tof::io::NpyArray> array =
      tof::io::ParseNpy(std::span<const std::byte>(
          reinterpret_cast<const std::byte*>(data), size));
  if (!array.ok()) return 0;
  tof::StatusOr<std::vector<std::byte>> bytes =
      tof::io::SerializeNpy(array->dtype, array->shape, array->bytes);
  if (!bytes.ok())
    Fail("a parsed array does not serialise: " + bytes.status().message());
  tof::StatusOr<tof::io::NpyArray> again = tof::io::ParseNpy(*bytes);
  if (!again.ok())
    Fail("a serialised array does not parse: " + again.status().message());
  if (again->dtype != array->dtype || again->shape != array->shape ||
      again->bytes != array->bytes) {
    Fail("an array reads back different");
  }
  if (array->dtype != tof::io::NpyDtype::kComplex128) {
    tof::StatusOr<std::vector<double>> values = tof::io::NpyToFloat64(*array);
    if (!values.ok()) Fail("NpyToFloat64: " + values.status().message());
    if (static_cast<std::int64_t>(values->size()) != array->element_count()) {
      Fail("NpyToFloat64 returned the wrong count");
    }
  }
  return 0;
}
