// Placeholder translation unit so idmp::plan links before its first component lands.
namespace idmp::plan {
const char* plan_version() { return "0.1.0"; }
}  // namespace idmp::plan
