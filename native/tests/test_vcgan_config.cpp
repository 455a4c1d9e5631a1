// The typed training configuration: presets, the parameter table, overrides and their checks.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <functional>
#include <set>

#include "autodt/core/error.h"
#include "autodt/vcgan/config.h"
#include "test_data.h"

using namespace autodt;

namespace {

std::string usage_message(const std::function<void()>& f) {
  try {
    f();
  } catch (const UsageError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no UsageError";
  return {};
}

}  // namespace

TEST(VcganConfig, PresetsAreTheirValues) {
  const TrainConfig fast = preset_config(Preset::fast), paper = preset_config(Preset::paper),
                    tiny = preset_config(Preset::tiny);
  EXPECT_EQ(fast.vae.iterations, 400);
  EXPECT_EQ(paper.vae.iterations, 5000);
  EXPECT_EQ(tiny.vae.latent, 32);
  EXPECT_FALSE(fast.simnet.hubness.has_value());
  EXPECT_EQ(paper.simnet.hubness, 0.0);
  EXPECT_TRUE(paper.gan.residual);
  EXPECT_EQ(paper.gan.retrieval_weight, 0.0);
  EXPECT_EQ(parse_preset("paper"), Preset::paper);
  EXPECT_THROW(parse_preset("huge"), UsageError);
  for (Preset p : {Preset::fast, Preset::paper, Preset::tiny}) EXPECT_NO_THROW(validate(preset_config(p)));
}

TEST(VcganConfig, TableCoversEveryKeyOnce) {
  std::set<std::string> keys;
  for (const auto& p : parameters()) {
    EXPECT_TRUE(keys.insert(p.key).second) << p.key;
    EXPECT_FALSE(p.meaning.empty()) << p.key;
    EXPECT_LE(p.min, p.max) << p.key;
  }
  EXPECT_TRUE(keys.count("gan.d_lr"));
  EXPECT_THROW(parameter_value(TrainConfig{}, "gan.nope"), UsageError);
}

TEST(VcganConfig, OverridesAreTypedAndChecked) {
  TrainConfig c = preset_config(Preset::fast);
  apply_override(c, "gan.d_lr=3e-4");
  EXPECT_DOUBLE_EQ(c.gan.d_lr, 3e-4);
  apply_override(c, "gan.residual=true");
  EXPECT_TRUE(c.gan.residual);
  apply_override(c, "simnet.hubness=0.5");
  EXPECT_EQ(c.simnet.hubness, 0.5);
  apply_override(c, "simnet.hubness=auto");
  EXPECT_FALSE(c.simnet.hubness.has_value());
  EXPECT_EQ(format_parameter(c, "simnet.hubness"), "auto");
  EXPECT_EQ(format_parameter(c, "gan.d_lr"), "0.0003");
  apply_override(c, "proxy.vertices=12000");
  EXPECT_EQ(format_parameter(c, "proxy.vertices"), "12000");  // not 1.2e+04
  // Each message names the key and what it accepts.
  EXPECT_NE(usage_message([&] { apply_override(c, "latent=0"); }).find("'latent' must be an integer in [1, 4096], got 0"),
            std::string::npos);
  EXPECT_NE(usage_message([&] { apply_override(c, "latent=2.5"); }).find("integer"), std::string::npos);
  EXPECT_NE(usage_message([&] { apply_override(c, "gan.batch=0"); }).find("gan.batch"), std::string::npos);
  EXPECT_NE(usage_message([&] { apply_override(c, "vae.iterations=-5"); }).find("vae.iterations"), std::string::npos);
  EXPECT_NE(usage_message([&] { apply_override(c, "simnet.validation=1.5"); }).find("[0, 0.9]"), std::string::npos);
  EXPECT_NE(usage_message([&] { apply_override(c, "latent=auto"); }).find("got auto"), std::string::npos);
  EXPECT_NE(usage_message([&] { apply_override(c, "vae.lr=fast"); }).find("got 'fast'"), std::string::npos);
  EXPECT_NE(usage_message([&] { apply_override(c, "vae.lr=nan"); }).find("vae.lr"), std::string::npos);
  EXPECT_NE(usage_message([&] { apply_override(c, "nokey=1"); }).find("unknown hyperparameter 'nokey'"), std::string::npos);
  EXPECT_NE(usage_message([&] { apply_override(c, "latent"); }).find("KEY=VALUE"), std::string::npos);
  EXPECT_NE(usage_message([&] { apply_override(c, "simnet.lfd_low=5"); }).find("below"), std::string::npos);
  // A failed override changes nothing else: the values set before are kept.
  EXPECT_DOUBLE_EQ(c.gan.d_lr, 3e-4);
}

TEST(VcganConfig, ValidateCatchesFieldsSetInCode) {
  TrainConfig c = preset_config(Preset::tiny);
  c.gan.batch = 0;
  EXPECT_NE(usage_message([&] { validate(c); }).find("gan.batch"), std::string::npos);
  c = preset_config(Preset::tiny);
  c.simnet.hubness = 2.0;
  EXPECT_NE(usage_message([&] { validate(c); }).find("simnet.hubness"), std::string::npos);
}

TEST(VcganConfig, FormattedValuesReadBackExactly) {
  TrainConfig c = preset_config(Preset::paper);
  TrainConfig copy = preset_config(Preset::fast);
  for (const auto& p : parameters()) apply_override(copy, p.key + "=" + format_parameter(c, p.key));
  for (const auto& p : parameters()) EXPECT_EQ(parameter_value(copy, p.key), parameter_value(c, p.key)) << p.key;
}

TEST(VcganConfig, CliRefusesOutOfRangeWithOneLine) {
  const auto r = test::run_cli("train --source a --target b --model m --set latent=-4");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("'latent' must be an integer in [1, 4096], got -4"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  for (const char* rounds : {"-1", "101", "2.5"}) {
    const auto a = test::run_cli(std::string("train --source a --target b --model m --set direct.align_rounds=") + rounds);
    EXPECT_EQ(a.exit_code, 2) << rounds;
    EXPECT_NE(a.err.find("'direct.align_rounds' must be an integer in [0, 100]"), std::string::npos) << a.err;
    EXPECT_FALSE(std::filesystem::exists("m")) << rounds;
  }
  const auto list = test::run_cli("train --list-params");
  EXPECT_EQ(list.exit_code, 0);
  EXPECT_NE(list.out.find("simnet.hubness"), std::string::npos);
  EXPECT_NE(list.out.find("auto or a number in [0, 1]"), std::string::npos);
}

// README.md holds the table as `autodt train --list-params --markdown` prints it.
TEST(VcganConfig, ReadmeListsTheTable) {
  std::ifstream in(AUTODT_README);
  ASSERT_TRUE(in) << AUTODT_README;
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string readme = ss.str(), begin = "<!-- parameters: autodt train --list-params --markdown -->\n",
                    end = "<!-- /parameters -->";
  const auto a = readme.find(begin), b = readme.find(end);
  ASSERT_NE(a, std::string::npos);
  ASSERT_NE(b, std::string::npos);
  const auto r = test::run_cli("train --list-params --markdown");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(readme.substr(a + begin.size(), b - a - begin.size()), r.out)
      << "README.md's parameter table is out of date: paste the output of autodt train --list-params --markdown";
}
