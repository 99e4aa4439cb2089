// OMPL pieces whose random streams start from the request's seed on every call.
//
// OMPL's RNG::setSeed is process-wide: it seeds the generator that each later RNG draws its own seed
// from, so a plan depended on every OMPL call made before it in the process. In workcell_bench, CHOMP's
// RRTConnect fall-back solved cell 18 inside a 100-cell run and failed on the same cell run alone. Here
// the planner's, the state sampler's and the simplifier's generators are seeded from OmplConfig::seed
// per call, so one request gives one answer (unless a time limit cuts the search short).
#pragma once

#include <ompl/base/SpaceInformation.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>

#include <cstdint>
#include <memory>

namespace idmp::plan::detail {

// Distinct, fixed streams for the pieces of one call (any odd constants would do).
constexpr std::uint32_t kPlannerStream = 0x9E3779B9u, kSimplifierStream = 0x85EBCA6Bu;

class SeededRRTConnect : public ompl::geometric::RRTConnect {
 public:
  SeededRRTConnect(const ompl::base::SpaceInformationPtr& si, std::uint32_t seed) : RRTConnect(si) {
    rng_.setLocalSeed(seed ^ kPlannerStream);
  }
};

class SeededSimplifier : public ompl::geometric::PathSimplifier {
 public:
  SeededSimplifier(const ompl::base::SpaceInformationPtr& si, std::uint32_t seed) : PathSimplifier(si) {
    rng_.setLocalSeed(seed ^ kSimplifierStream);
  }
};

// The k-th sampler allocated on this space (by the planner or the simplifier) gets seed + k.
inline void seed_state_samplers(const ompl::base::SpaceInformationPtr& si, std::uint32_t seed) {
  class Sampler : public ompl::base::RealVectorStateSampler {
   public:
    Sampler(const ompl::base::StateSpace* space, std::uint32_t s) : RealVectorStateSampler(space) {
      rng_.setLocalSeed(s);
    }
  };
  auto count = std::make_shared<std::uint32_t>(0);
  si->getStateSpace()->setStateSamplerAllocator([seed, count](const ompl::base::StateSpace* space) {
    return std::make_shared<Sampler>(space, seed + (*count)++);
  });
}

}  // namespace idmp::plan::detail
