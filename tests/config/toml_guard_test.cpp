// The check that keeps non-ASCII bytes away from toml++ 3.3.0 except inside strings and comments (toml++ reaches
// __builtin_unreachable on many of them elsewhere; docs/hardening.md). It must pass every valid use of UTF-8 and
// refuse every byte toml++ would lex as part of a bare word — including after a quote that cannot open a string.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "config/toml_guard.hpp"
#include "modloco/config.hpp"

using modloco::ConfigError;
using modloco::detail::refuse_non_ascii_outside_strings;

namespace {
std::string read(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

TEST(TomlGuard, PassesNonAsciiInsideEveryKindOfStringAndComment) {
  const char* ok[] = {
      "a = \"caf\xC3\xA9\"\n",
      "a = 'caf\xC3\xA9'\n",
      "a = \"\"\"x\n\xC3\xA9\n\"\"\"\n",
      "a = '''x\n\xC3\xA9\n'''\n",
      "\"\xC3\xA9t\xC3\xA9\" = 1\n",
      "[t.\"\xC3\xA9\"]\nx = 1\n",
      "a.'\xC3\xA9' = 1\n",
      "a = [\"\xC3\xA9\", '\xC3\xA8']\n",
      "a = [\n  \"\xC3\xA9\",\n  '\xC3\xA8',\n]\n",
      "a = { b = \"\xC3\xA9\", c = '\xC3\xA8' }\n",
      "a = 1  # \xC2\xB0 in a comment\n",
      "\xEF\xBB\xBF" "a = 1\n",
      "a = \"x\\\"\xC3\xA9\"\n",            // an escaped quote does not end the string
      "a = \"\"\"two \"\" quotes \xC3\xA9\"\"\"\n",
      "a = [[1, 2], ['\xC3\xA9']]\n",       // nested arrays
      "a = [ # a comment\n  1,\n  \"\xC3\xA9\", # \xC2\xB0\n]\n",
      "a = {}\nb = '\xC3\xA9'\n",            // an empty inline table
      "a = { b.c = 1, 'd' = \"\xC3\xA9\" }\n",
      "[[t]]\nx = \"\xC3\xA9\"\n",          // an array of tables
      "a = 1979-05-27 07:32:00Z\nb = '\xC3\xA9'\n",
  };
  for (const char* text : ok) EXPECT_NO_THROW(refuse_non_ascii_outside_strings(text, "t.toml")) << text;
}

TEST(TomlGuard, RefusesNonAsciiInBareWordsAndAfterAQuoteThatOpensNoString) {
  const char* bad[] = {
      "\xC3\xA9 = 1\n",                     // a bare key
      "a = 1\xC2\xB0\n",                    // after a number
      "a = 7lo'co\xC2\xB0\n",               // a quote inside a bare word opens no string
      "a =0\"x\xCC\x9E\n",                  // nor one straight after a number
      "a = \"x\" \xC3\xA9\n",               // after a closed string
      "a = \"x\" \"\xC3\xA9\"\n",           // a second quote right after a string opens none either
      "a = \"x\n\xC3\xA9 = 1\n",            // a single-line string ends at the line's end
      "a = 05/['x\xD1\xBC'\n",             // a '[' inside a bare word opens no array, so no string (finding 8)
      "[t] 'x\xC3\xA9'\n",                 // nor does a quote after a table header
      "a = [1 'x\xC3\xA9']\n",             // nor one after an array element without a comma
      "a = {b 'x\xC3\xA9'}\n",             // nor one after a bare key in an inline table
      // in a multi-line string, a non-ASCII character after a backslash and any whitespace (finding 9); the
      // last is valid TOML that toml++ 3.3.0 cannot read safely
      "a = \"\"\"x\\\xC3\xA9\"\"\"\n",
      "a = \"\"\"x\\ \xC3\xA9\"\"\"\n",
      "a = \"\"\"x\\\n  \xC3\xA9\"\"\"\n",
      "\"\"\"k\\\xC3\xA9\"\"\" = 1\n",          // three quotes in a key's place are read as such a string too
  };
  for (const char* text : bad) EXPECT_THROW(refuse_non_ascii_outside_strings(text, "t.toml"), ConfigError) << text;
}

TEST(TomlGuard, RefusesTheFuzzFindings) {
  // each of these reached toml++'s unreachable branch under an earlier guard (fuzz/run.sh, clang ASan + UBSan)
  const std::filesystem::path data = std::filesystem::path(MODLOCO_SOURCE_DIR) / "data/fuzz";
  for (const char* file : {"config/regressions/toml-unreachable-e-acute-key.toml",
                           "config/regressions/toml-unreachable-nonascii-key.toml",
                           "config/regressions/config-quote-then-degree-sign.toml",
                           "config/regressions/config-quote-then-nonascii.toml",
                           "config/regressions/config-quote-after-bracket-in-a-bare-value.toml",
                           "sweep/regressions/sweep-triple-quote-as-a-key.toml",
                           "sweep/regressions/sweep-quote-then-combining-mark.toml"}) {
    ASSERT_TRUE(std::filesystem::exists(data / file)) << file;
    EXPECT_THROW(refuse_non_ascii_outside_strings(read(data / file), file), ConfigError) << file;
  }
}
