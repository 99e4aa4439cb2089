#pragma once
// Umbrella header of libidmp (targets idmp::idmp = idmp::core + idmp::io + idmp::sim). The planning
// suite has its own headers under <idmp/plan/> (target idmp::plan).
#include <idmp/version.hpp>

// core: the field and the mapper
#include <idmp/camera.hpp>
#include <idmp/config.hpp>
#include <idmp/distance_field.hpp>
#include <idmp/field_snapshot.hpp>
#include <idmp/mapper.hpp>
#include <idmp/mesh.hpp>
#include <idmp/observed_space.hpp>
#include <idmp/types.hpp>

// io: files
#include <idmp/io/config_json.hpp>
#include <idmp/io/joints.hpp>
#include <idmp/io/map_file.hpp>
#include <idmp/io/mesh_io.hpp>
#include <idmp/io/png.hpp>
#include <idmp/io/points_io.hpp>
#include <idmp/io/sequence_reader.hpp>
#include <idmp/io/sequence_writer.hpp>
#include <idmp/io/slice_render.hpp>

// sim: the depth-camera simulator
#include <idmp/sim/motion.hpp>
#include <idmp/sim/scenario.hpp>
#include <idmp/sim/shapes.hpp>
#include <idmp/sim/simulator.hpp>
