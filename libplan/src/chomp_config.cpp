// ChompConfig::validate: kept apart from the optimiser so chomp.cpp holds only the iteration.
#include <cmath>
#include <string>
#include <utility>

#include "idmp/plan/chomp.hpp"
#include "idmp/types.hpp"

namespace idmp::plan {

void ChompConfig::validate() const {
  auto bad = [](const char* f) { throw InvalidInput(std::string("ChompConfig.") + f + " is out of range"); };
  if (num_waypoints < 3) bad("num_waypoints");
  if (max_iterations < 0) bad("max_iterations");
  if (!(learning_rate > 0)) bad("learning_rate");
  if (!(smoothness_weight >= 0)) bad("smoothness_weight");
  if (!(obstacle_weight >= 0)) bad("obstacle_weight");
  if (!(ridge_factor >= 0)) bad("ridge_factor");
  if (!(epsilon_m > 0)) bad("epsilon_m");
  if (!(joint_update_limit_rad > 0)) bad("joint_update_limit_rad");
  if (!(check_step_m > 0)) bad("check_step_m");
  if (!(self_epsilon_m > 0)) bad("self_epsilon_m");
  if (!(self_collision_weight >= 0)) bad("self_collision_weight");
  if (joint_limit_projection_iterations < 0) bad("joint_limit_projection_iterations");
  if (initial_guesses < 1) bad("initial_guesses");
  if (guess_samples < 1) bad("guess_samples");
  if (guesses_tried < 1) bad("guesses_tried");
  if (iterations_per_guess < 0) bad("iterations_per_guess");
  if (stall_iterations < 1) bad("stall_iterations");
  if (!(stall_progress_m >= 0)) bad("stall_progress_m");
  if (!(roadmap_time_s >= 0) || !std::isfinite(roadmap_time_s)) bad("roadmap_time_s");
  if (!(roadmap_pad_rad >= 0) || !std::isfinite(roadmap_pad_rad)) bad("roadmap_pad_rad");
  for (const auto& [v, name] : {std::pair{roadmap_samples, "roadmap_samples"}, {roadmap_batches, "roadmap_batches"},
                                 {roadmap_neighbours, "roadmap_neighbours"}, {roadmap_rounds, "roadmap_rounds"}})
    if (v < 1) bad(name);
  if (!(roadmap_margin_m > 0) || !std::isfinite(roadmap_margin_m)) bad("roadmap_margin_m");
  if (roadmap_seed < 0) bad("roadmap_seed");
  if (roadmap_after_guesses < 0) bad("roadmap_after_guesses");
  if (hopeless_iterations < 1) bad("hopeless_iterations");
  if (!(hopeless_depth_m >= 0) || !std::isfinite(hopeless_depth_m)) bad("hopeless_depth_m");
  if (seed_smoothing_iterations < 0) bad("seed_smoothing_iterations");
  if (!(ompl_seed_time_s >= 0) || !std::isfinite(ompl_seed_time_s)) bad("ompl_seed_time_s");
  if (!(target_clearance_m >= 0)) bad("target_clearance_m");
  if (!(success_clearance_m >= 0) || !std::isfinite(success_clearance_m)) bad("success_clearance_m");
}

}  // namespace idmp::plan
