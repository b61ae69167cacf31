#include <gtest/gtest.h>

#include <string>
#include <tuple>
#include <utility>

#include "modloco/config.hpp"

using namespace modloco;

TEST(Config, DefaultsAreTheSeeds) {
  Scenario s;
  EXPECT_DOUBLE_EQ(s.dock.d_max_cm, 0.24);
  EXPECT_DOUBLE_EQ(s.dock.l_max_cm, 0.4);
  EXPECT_DOUBLE_EQ(s.dock.delta_max_deg, 7);
  EXPECT_DOUBLE_EQ(s.module.kp, 40);
  EXPECT_DOUBLE_EQ(s.module.motor_fmax, 5);
  EXPECT_DOUBLE_EQ(s.world.step, 0.001);
  EXPECT_NO_THROW(validate(s));
}

TEST(Config, DumpReadsBackToTheSameHash) {
  Scenario s;
  s.dock.l_max_cm = 0.6;
  s.world.iterations = 7;
  s.assembly.legs = false;
  Scenario t;
  apply_toml(t, dump_toml(s), "dump");
  EXPECT_EQ(config_hash(s), config_hash(t));
  EXPECT_NE(config_hash(s), config_hash(Scenario{}));
}

// a string parameter read from TOML escapes may hold control characters; the dump must escape them again
// (fuzz finding 10: `link_type = "x\\\b"` dumped a raw backspace, which TOML forbids in a string)
TEST(Config, DumpEscapesControlCharactersInStrings) {
  Scenario s;
  apply_toml(s, "[cpg]\nlink_type = \"a\\\\\\b\\u0001\\t\\\"q\\u007F\"\n", "t.toml");
  ASSERT_EQ(s.cpg.link_type, std::string("a\\\b\x01\t\"q\x7F"));
  Scenario t;
  ASSERT_NO_THROW(apply_toml(t, dump_toml(s), "dump"));
  EXPECT_EQ(t.cpg.link_type, s.cpg.link_type);
  EXPECT_EQ(config_hash(s), config_hash(t));
}

TEST(Config, OverridesApply) {
  Scenario s;
  apply_toml(s, "[dock]\nl_max_cm = 0.8\ndelta_max_deg = 15\n[world]\niterations = 10\n", "x.toml");
  EXPECT_DOUBLE_EQ(s.dock.l_max_cm, 0.8);
  EXPECT_DOUBLE_EQ(s.dock.delta_max_deg, 15);
  EXPECT_EQ(s.world.iterations, 10);
  set_param(s, "dock.l_max_cm", "0.2", "--set");
  EXPECT_DOUBLE_EQ(s.dock.l_max_cm, 0.2);
}

struct BadCase {
  const char* text;
  const char* key;
  int line;
  const char* words;
};

class BadConfig : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadConfig, IsRefusedNamingFileLineAndKey) {
  const BadCase& c = GetParam();
  Scenario s;
  try {
    apply_toml(s, c.text, "bad.toml");
    FAIL() << "accepted: " << c.text;
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), c.key) << e.what();
    EXPECT_EQ(e.line(), c.line) << e.what();
    EXPECT_EQ(e.file(), "bad.toml");
    EXPECT_NE(std::string(e.what()).find(c.words), std::string::npos) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BadConfig,
    ::testing::Values(BadCase{"[dock]\nl_maxx_cm = 0.4\n", "dock.l_maxx_cm", 2, "did you mean 'dock.l_max_cm'"},
                      BadCase{"[dock]\nl_max_cm = \"wide\"\n", "dock.l_max_cm", 2, "wrong type: a string"},
                      BadCase{"[world]\niterations = 2.5\n", "world.iterations", 2, "wrong type: a float"},
                      BadCase{"[world]\n\nstep = -1.0\n", "world.step", 3, "out of range"},
                      BadCase{"[dock]\ndelta_max_deg = 400\n", "dock.delta_max_deg", 2, "allowed: float in [0.0, 180.0] deg"},
                      BadCase{"[dock]\nenabled = 3\n", "dock.enabled", 2, "wrong type: an integer"},
                      BadCase{"[assembly]\nmodules = -4\n", "assembly.modules", 2, "out of range"},
                      BadCase{"[world]\nstep = nan\n", "world.step", 2, "not finite"},
                      BadCase{"[world]\nstep = [1, 2]\n", "world.step", 2, "an array"},
                      BadCase{"nosection = 1\n", "nosection", 1, "unknown key"},
                      // the last part within its table, and a unit suffix left off (was: 'dock.fmax')
                      BadCase{"[dock]\nd_max = 2\n", "dock.d_max", 2, "did you mean 'dock.d_max_cm'"},
                      BadCase{"d_max = 2\n", "d_max", 1, "did you mean 'dock.d_max_cm'"},
                      BadCase{"[assembly]\nd_max_cm = 2\n", "assembly.d_max_cm", 2, "did you mean 'dock.d_max_cm'"},
                      BadCase{"[assembly]\nmodlues = 2\n", "assembly.modlues", 2, "did you mean 'assembly.modules'"},
                      BadCase{"[dock\nl_max_cm = 1\n", "", 1, "TOML syntax"},
                      // above kMaxSeed by one: rounded to a double it equalled the bound and was accepted
                      BadCase{"[assembly]\nseed = 9200000000000000001\n", "assembly.seed", 2, "out of range"}),
    [](const ::testing::TestParamInfo<BadCase>& i) { return "case" + std::to_string(i.index); });

TEST(Config, CrossChecksNameTheKey) {
  Scenario s;
  s.assembly.modules = 1000;
  try {
    validate(s);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "assembly.modules");
  }
}

TEST(Config, SetParamRefusesBadText) {
  Scenario s;
  EXPECT_THROW(set_param(s, "dock.l_max_cm", "0.4cm", "--set"), ConfigError);
  EXPECT_THROW(set_param(s, "dock.nope", "1", "--set"), ConfigError);
  EXPECT_THROW(set_param(s, "world.iterations", "1e3", "--set"), ConfigError);
}

// issue 19's two choices are checked with the scenario, so that optimise and evaluate refuse them with exit 2
TEST(Config, AdaptRuleAndPhaseGenomeAreCheckedNamingTheKey) {
  for (const auto& [key, bad, good] : {std::tuple{"cpg.adapt_rule", "fast", "phase"},
                                       std::tuple{"locomotion.phase_genome", "ring", "tree"},
                                       std::tuple{"locomotion.phase_genome", "per_oscillator ", "per_oscillator"},
                                       // issue 22's hold and face rules
                                       std::tuple{"dock.hold", "glue", "servo"},
                                       std::tuple{"dock.face_rule", "nearest", "normal"},
                                       std::tuple{"module.brake", "anchor", "servo"},
                                       std::tuple{"locomotion.finer_springs", "softer", "same"}}) {
    Scenario s;
    set_param(s, key, good, "--set");
    EXPECT_NO_THROW(validate(s)) << key << " = " << good;
    set_param(s, key, bad, "--set");
    try {
      validate(s);
      FAIL() << key << " = '" << bad << "' accepted";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.key(), key);
      EXPECT_NE(std::string(e.what()).find(bad), std::string::npos) << e.what();
    }
  }
}

// keys added after the config hash was defined count only away from their default: a scenario that leaves them
// alone has the hash it had before they existed (old runs resume, sweep ids stay), one that sets them does not
TEST(Config, KeysAddedLaterChangeTheHashOnlyAwayFromTheirDefault) {
  const Scenario defaults;
  for (const auto& [key, other] :
       {std::pair{"cpg.adapt_rule", "phase"}, std::pair{"locomotion.phase_genome", "tree"},
        std::pair{"dock.hold", "servo"}, std::pair{"dock.hold_erp", "0.25"}, std::pair{"dock.face_rule", "normal"},
        std::pair{"module.brake", "servo"}, std::pair{"module.brake_erp", "0.25"},
        std::pair{"locomotion.finer_springs", "same"}, std::pair{"world.ground_spring", "1000.0"}}) {
    Scenario s;
    set_param(s, key, get_param(defaults, key), "--set");
    EXPECT_EQ(config_hash(s), config_hash(defaults)) << key;
    set_param(s, key, other, "--set");
    EXPECT_NE(config_hash(s), config_hash(defaults)) << key;
    Scenario t;
    apply_toml(t, dump_toml(s), "dump");
    EXPECT_EQ(get_param(t, key), other);
    EXPECT_EQ(config_hash(t), config_hash(s));
  }
}

// cpg.adapt_rule and locomotion.phase_genome: one list of names in the params layer, which the scenario's check,
// the parsers and to_string all use; the messages are those from before the lists moved there
TEST(Config, AdaptRuleAndPhaseGenomeNamesAreOneList) {
  auto message = [](Scenario s) {
    try {
      validate(s);
    } catch (const ConfigError& e) {
      return e.key() + ": " + e.what();
    }
    return std::string("accepted");
  };
  Scenario s;
  s.cpg.adapt_rule = "fast";
  EXPECT_NE(message(s).find("cpg.adapt_rule: "), std::string::npos);
  EXPECT_NE(message(s).find("'fast' is not \"seed\" or \"phase\""), std::string::npos) << message(s);
  s = Scenario{};
  s.locomotion.phase_genome = "ring";
  EXPECT_NE(message(s).find("'ring' is not \"seed\", \"per_oscillator\" or \"tree\""), std::string::npos)
      << message(s);
  for (const char* name : adapt_rule_names()) {
    EXPECT_STREQ(to_string(parse_adapt_rule(name)), name);
    s = Scenario{};
    s.cpg.adapt_rule = name;
    EXPECT_EQ(message(s), "accepted");
  }
  for (const char* name : phase_genome_names()) {
    EXPECT_STREQ(to_string(parse_phase_genome(name)), name);
    s = Scenario{};
    s.locomotion.phase_genome = name;
    EXPECT_EQ(message(s), "accepted");
  }
  try {
    parse_adapt_rule("fast");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "adaptive rule must be \"seed\" or \"phase\", not \"fast\"");
  }
  try {
    parse_phase_genome("ring");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "unknown phase genome 'ring' (seed, per_oscillator or tree)");
  }
}
