// map_snapshot (map_file.hpp), apart from the file format so the parsers build without the GP core.
#include <idmp/io/map_file.hpp>

namespace idmp {

std::shared_ptr<const FieldSnapshot> map_snapshot(const LoadedMap& map) {
  Mapper mapper(map.config);
  mapper.reset_points(map.points_W, map.normals_W);
  return mapper.snapshot();  // immutable and self-contained: outlives the mapper
}

}  // namespace idmp
