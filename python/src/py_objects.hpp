#pragma once
// The C++ objects behind idmp.Mapper and idmp.DistanceField, shared by the binding units that accept
// either (idmp.plan takes a Mapper, a DistanceField or a Snapshot as its map).
#include <pybind11/pybind11.h>
#include <idmp/distance_field.hpp>
#include <idmp/mapper.hpp>

#include <memory>
#include <mutex>

namespace idmp_py {
namespace py = pybind11;

// The C++ Mapper allows one mutating thread at a time; the GIL is released during updates, so the
// wrapper serialises mutation itself. Queries go through snapshot(), which is safe at any time.
struct PyMapper {
  explicit PyMapper(const idmp::MapperConfig& cfg) : mapper(std::make_unique<idmp::Mapper>(cfg)) {}
  std::unique_ptr<idmp::Mapper> mapper;
  std::mutex mutation;
};

// Mutations are serialised by a mutex because the C++ field allows only one mutating thread and the
// GIL is released while they run. Queries read the published snapshot and never take the mutex.
struct PyField {
  explicit PyField(const idmp::FieldConfig& cfg) : field((cfg.validate(), cfg)) {}
  idmp::DistanceField field;
  std::mutex mutation;
};

// idmp.Snapshot: one published, immutable map (what a planner plans on while the mapper goes on).
struct PySnapshot {
  std::shared_ptr<const idmp::FieldSnapshot> snap;
};

/// The current snapshot of an idmp.Mapper, idmp.DistanceField or idmp.Snapshot; ValueError naming
/// `what` for anything else.
std::shared_ptr<const idmp::FieldSnapshot> snapshot_of(const py::handle& obj, const char* what);

}  // namespace idmp_py
