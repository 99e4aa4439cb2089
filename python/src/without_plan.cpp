// Builds without libplan (IDMP_BUILD_PLAN=OFF) compile this file instead of plan_*.cpp: the module then
// has no `idmp.plan` submodule, and `import idmp` works the same otherwise.
#include "bindings.hpp"

namespace idmp_py {

void bind_plan(pybind11::module_&) {}

}  // namespace idmp_py
