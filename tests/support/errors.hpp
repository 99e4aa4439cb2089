#pragma once
// The message of the InvalidInput a call throws, or "<no error>": tests assert on its content.
#include <functional>
#include <string>

#include "idmp/types.hpp"

namespace idmp::test {

inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const idmp::InvalidInput& e) {
    return e.what();
  }
  return "<no error>";
}

}  // namespace idmp::test
