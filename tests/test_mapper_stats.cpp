// UpdateStats::for_each_field lists every field once: the CLI report, the Python dict and the tools
// take the stats from it, so a field it missed would silently vanish from all of them.
#include <gtest/gtest.h>
#include <idmp/mapper.hpp>

#include <cstdint>
#include <set>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace {

struct Visit {
  std::string name;
  std::uintptr_t begin, end;  // the member's bytes, as offsets into the struct
};

template <class S>
std::vector<Visit> visits(S& s) {
  std::vector<Visit> out;
  const auto base = reinterpret_cast<std::uintptr_t>(&s);
  s.for_each_field([&](const char* name, auto& member) {
    const auto at = reinterpret_cast<std::uintptr_t>(&member) - base;
    out.push_back({name, at, at + sizeof(member)});
  });
  return out;
}

TEST(UpdateStatsVisitor, VisitsEveryByteOnceWithUniqueNames) {
  idmp::UpdateStats st;
  const std::vector<Visit> v = visits(st);
  std::size_t bytes = 0;
  std::set<std::string> names;
  for (const Visit& a : v) {
    bytes += a.end - a.begin;
    EXPECT_LE(a.end, sizeof(idmp::UpdateStats)) << a.name << " lies outside the struct";
    EXPECT_TRUE(names.insert(a.name).second) << a.name << " visited twice";
    for (const Visit& b : v) {
      if (&a != &b) {
        EXPECT_TRUE(a.end <= b.begin || b.end <= a.begin) << a.name << " overlaps " << b.name;
      }
    }
  }
  // Non-overlapping members whose sizes add up to the struct: every field is visited (the struct has no
  // padding; a new field that adds some fails here too, which is the point: check the visitor).
  EXPECT_EQ(bytes, sizeof(idmp::UpdateStats));
}

TEST(UpdateStatsVisitor, ConstAndMutableVisitTheSameFields) {
  idmp::UpdateStats st;
  const idmp::UpdateStats& cst = st;
  const std::vector<Visit> a = visits(st), b = visits(cst);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].name, b[i].name);
    EXPECT_EQ(a[i].begin, b[i].begin) << a[i].name;
  }
}

// The reports name a stage by its field without "ms_" and treat every double as a stage time.
TEST(UpdateStatsVisitor, StageTimesAreTheDoublesNamedMs) {
  idmp::UpdateStats st;
  std::size_t stages = 0;
  st.for_each_field([&](const char* name, auto& member) {
    using T = std::remove_cvref_t<decltype(member)>;
    const bool ms = std::string(name).rfind("ms_", 0) == 0;
    EXPECT_EQ(ms, (std::is_same_v<T, double>)) << name;
    if constexpr (!std::is_same_v<T, double>) {
      EXPECT_TRUE((std::is_same_v<T, std::size_t>)) << name;
    }
    stages += ms;
  });
  EXPECT_GT(stages, 0u);
}

// The visitor hands out the members themselves: writing through it shows in the named fields.
TEST(UpdateStatsVisitor, WritesReachTheNamedMembers) {
  idmp::UpdateStats st;
  int k = 1;
  st.for_each_field([&](const char*, auto& member) { member = static_cast<std::remove_cvref_t<decltype(member)>>(k++); });
  EXPECT_EQ(st.points_in, 1u);
  EXPECT_EQ(st.refit_leaves, 6u);
  EXPECT_EQ(st.ms_points, 7.0);
  EXPECT_EQ(st.ms_total, 13.0);
}

}  // namespace
