// The parameter table: its defaults are the configuration's, every default is valid, every
// bound is enforced by the readers, and the shipped estimator files are the built-in sets.
#include <cmath>
#include <fstream>
#include <limits>

#include <gtest/gtest.h>

#include "hfr_egomotion/runtime/parameters.h"

using namespace hfr_egomotion;

namespace
{
/// Writes `text` to a temporary YAML file and returns its path.
std::string yamlFile(const std::string& text)
{
  const std::string path = ::testing::TempDir() + "hfr_parameters_test.yaml";
  std::ofstream(path) << "%YAML:1.0\n" << text;
  return path;
}

void expectSameConfig(const EstimatorConfig& a, const EstimatorConfig& b, const std::string& what)
{
  for (const ConfigField& f : estimatorConfigFields())
  {
    if (f.real)
      EXPECT_EQ(a.*(f.real), b.*(f.real)) << what << ": " << f.name;
    else if (f.integer)
      EXPECT_EQ(a.*(f.integer), b.*(f.integer)) << what << ": " << f.name;
    else
      EXPECT_EQ(a.*(f.flag), b.*(f.flag)) << what << ": " << f.name;
  }
  EXPECT_EQ(formatSchedule(a.schedule), formatSchedule(b.schedule)) << what;
  EXPECT_EQ(a.loss, b.loss) << what;
  EXPECT_EQ(a.moment_accumulation, b.moment_accumulation) << what;
}
}  // namespace

TEST(Parameters, TheShippedEstimatorFilesAreTheBuiltInSets)
{
  const std::string dir = HFR_CONFIG_DIR;
  expectSameConfig(loadEstimatorConfig(dir + "/estimator_120hz.yaml"), EstimatorConfig::forFrameRate(120.0),
                   "estimator_120hz.yaml");
  expectSameConfig(loadEstimatorConfig(dir + "/estimator_30hz.yaml"), EstimatorConfig::forFrameRate(30.0),
                   "estimator_30hz.yaml");
}

TEST(Parameters, TheTableHoldsTheDefaultsAndEachDefaultIsInRange)
{
  const EstimatorConfig d;
  const std::vector<ParameterSpec> table = estimatorParameters(d);
  ASSERT_EQ(table.size(), estimatorConfigFields().size() + 3);  // and schedule, loss, accumulation
  EXPECT_EQ(findParameter(table, "sigma_intensity")->default_value, "0.02");
  EXPECT_EQ(findParameter(table, "schedule")->default_value, "1:2");
  EXPECT_EQ(findParameter(table, "loss")->default_value, "l2");
  EXPECT_EQ(findParameter(table, "basis_block_px")->default_value, "8");
  EXPECT_EQ(findParameter(table, "gain_compensation")->default_value, "false");
  EXPECT_EQ(findParameter(table, "nonexistent"), nullptr);
  for (const auto& group : { table, pipelineParameters(), motionBoundParameters() })
    for (const ParameterSpec& p : group)
    {
      EXPECT_FALSE(p.description.empty()) << p.name;
      if (p.type == ParameterType::Real || p.type == ParameterType::Integer)
        EXPECT_EQ(p.check(std::stod(p.default_value)), "") << p.name;
      else if (p.type == ParameterType::Text)
        EXPECT_EQ(p.checkText(p.default_value), "") << p.name;
    }
  EXPECT_TRUE(d.validate().empty());
}

TEST(Parameters, EveryBoundIsEnforcedAndNamed)
{
  // Each numeric field just outside its range (or a fraction for an integer): validate() and
  // the YAML reader refuse it, naming the field.
  for (const ConfigField& f : estimatorConfigFields())
  {
    std::vector<double> bad;
    if (std::isfinite(f.min))
      bad.push_back(f.min_open ? f.min : f.min - 1.0);
    if (std::isfinite(f.max))
      bad.push_back(f.max_open ? f.max : f.max + 1.0);
    if (f.integer)
      bad.push_back(f.min + 0.5);
    for (double v : bad)
    {
      EXPECT_NE(checkConfigField(f, v).find(f.name), std::string::npos) << f.name << " " << v;
      if (!f.flag && !f.integer)
      {
        EstimatorConfig c;
        c.*(f.real) = v;
        EXPECT_NE(c.validate().find(f.name), std::string::npos) << f.name << " " << v;
      }
      std::ostringstream text;
      text << f.name << ": " << v << "\n";
      try
      {
        loadEstimatorConfig(yamlFile(text.str()));
        ADD_FAILURE() << f.name << " = " << v << " was accepted";
      }
      catch (const std::invalid_argument& e)
      {
        EXPECT_NE(std::string(e.what()).find(f.name), std::string::npos) << e.what();
      }
    }
  }
}

TEST(Parameters, AWronglyTypedValueIsRefusedNotReplacedByTheDefault)
{
  for (const std::string& text : { std::string("sigma_intensity: abc\n"), std::string("threads: 1.5\n"),
                                   std::string("loss: 3\n"), std::string("schedule: 12\n"),
                                   std::string("sigma_intensity: \"0.02\"\n") })
  {
    try
    {
      loadEstimatorConfig(yamlFile(text));
      ADD_FAILURE() << text << " was accepted";
    }
    catch (const std::invalid_argument& e)
    {
      const std::string key = text.substr(0, text.find(':'));
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
  EXPECT_NO_THROW(loadEstimatorConfig(yamlFile("sigma_intensity: 1\nthreads: 2\nloss: cauchy\n")));
}

TEST(Parameters, RangesReadAsTheReadersApplyThem)
{
  ParameterSpec p;
  p.name = "x";
  p.type = ParameterType::Real;
  p.min = 0.0;
  p.max = std::numeric_limits<double>::infinity();
  p.min_open = true;
  p.max_open = true;
  EXPECT_EQ(p.range(), "(0, inf)");
  EXPECT_EQ(p.check(1.0), "");
  EXPECT_NE(p.check(0.0).find("outside (0, inf)"), std::string::npos);
  EXPECT_NE(p.check(std::nan("")).find("x"), std::string::npos);
  p.type = ParameterType::Integer;
  EXPECT_NE(p.check(2.5).find("integer"), std::string::npos);
  const std::vector<ParameterSpec> table = estimatorParameters();
  const ParameterSpec* loss = findParameter(table, "loss");
  ASSERT_NE(loss, nullptr);
  EXPECT_EQ(loss->checkText("tukey"), "");
  EXPECT_NE(loss->checkText("huber").find("one of l2, cauchy, tukey"), std::string::npos);
}

TEST(Parameters, TheIntegratedWarpNeedsTheMomentAccumulation)
{
  // The direct sum warps each pixel by its own flow: it cannot honour the integrated warp, and a
  // configuration asking for both is refused rather than run with the flow at the start.
  EstimatorConfig c;
  c.warp_integration_steps = 1;
  EXPECT_EQ(c.validate(), "");
  c.moment_accumulation = false;
  EXPECT_NE(c.validate().find("warp_integration_steps needs accumulation: moments"), std::string::npos);
  c.warp_integration_steps = 0;
  EXPECT_EQ(c.validate(), "");
}
