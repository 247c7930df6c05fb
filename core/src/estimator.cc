#include "tof/estimator.h"

#include <string>

namespace tof {

std::string_view MethodName(Method method) {
  switch (method) {
    case Method::kBaseline:
      return "baseline";
    case Method::kIdft:
      return "idft";
    case Method::kMatrixPencil:
      return "matrix-pencil";
  }
  return "unknown";
}

StatusOr<Method> ParseMethod(std::string_view name) {
  for (Method m : {Method::kBaseline, Method::kIdft, Method::kMatrixPencil}) {
    if (name == MethodName(m)) return m;
  }
  return InvalidArgument("unknown method '" + std::string(name) +
                         "' (expected baseline, idft or matrix-pencil)");
}

}  // namespace tof
