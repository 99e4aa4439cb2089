#pragma once
// PLY scalar type names shared by the mesh and point-cloud readers.
#include <string>

namespace idmp::io_detail {

/// Bytes of a PLY scalar type (both the classic and the sized names), 0 if unknown.
inline int ply_type_size(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32") return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

}  // namespace idmp::io_detail
