// The generated dynamic_reconfigure Config (cfg/Egomotion.cfg) against the parameter table:
// exactly the parameters marked safe to change while running, each with the table's default,
// minimum and maximum.
#include <cmath>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "hfr_egomotion/EgomotionConfig.h"
#include "hfr_egomotion/runtime/parameters.h"

using namespace hfr_egomotion;

namespace
{
/// The doubles and strings of a Config, by name.
std::map<std::string, double> doubles(const EgomotionConfig& c)
{
  dynamic_reconfigure::Config m;
  c.__toMessage__(m);
  std::map<std::string, double> out;
  for (const auto& d : m.doubles)
    out[d.name] = d.value;
  return out;
}

std::map<std::string, std::string> strings(const EgomotionConfig& c)
{
  dynamic_reconfigure::Config m;
  c.__toMessage__(m);
  std::map<std::string, std::string> out;
  for (const auto& s : m.strs)
    out[s.name] = s.value;
  return out;
}
}  // namespace

TEST(Reconfigure, TheConfigHoldsTheTablesRuntimeSafeParametersWithItsDefaultsAndBounds)
{
  const std::vector<ParameterSpec> table = estimatorParameters();
  std::set<std::string> safe, generated;
  for (const ParameterSpec& p : table)
    if (p.runtime_safe)
      safe.insert(p.name);
  const auto def = doubles(EgomotionConfig::__getDefault__());
  const auto lo = doubles(EgomotionConfig::__getMin__());
  const auto hi = doubles(EgomotionConfig::__getMax__());
  for (const auto& d : def)
  {
    generated.insert(d.first);
    const ParameterSpec* p = findParameter(table, d.first);
    ASSERT_NE(p, nullptr) << d.first;
    EXPECT_EQ(p->type, ParameterType::Real) << d.first;
    EXPECT_EQ(d.second, std::stod(p->default_value)) << d.first;
    EXPECT_EQ(lo.at(d.first), p->min) << d.first;
    EXPECT_EQ(hi.at(d.first), p->max) << d.first;
  }
  for (const auto& s : strings(EgomotionConfig::__getDefault__()))
  {
    generated.insert(s.first);
    const ParameterSpec* p = findParameter(table, s.first);
    ASSERT_NE(p, nullptr) << s.first;
    EXPECT_EQ(s.second, p->default_value) << s.first;
  }
  EXPECT_EQ(generated, safe);
}
