// CSV fields as RFC 4180 writes them, and aggregate.csv with a swept string value holding a comma (issue 22,
// item 12: its rows had more fields than the header).
#include <gtest/gtest.h>

#include <sstream>

#include "modloco/csv.hpp"
#include "modloco/sweep.hpp"

using namespace modloco;

TEST(Csv, PlainFieldsStayAsTheyAreAndOthersAreQuoted) {
  EXPECT_EQ(csv_field("0.25"), "0.25");
  EXPECT_EQ(csv_field(""), "");
  EXPECT_EQ(csv_field("quickstep"), "quickstep");
  EXPECT_EQ(csv_field("a,b"), "\"a,b\"");
  EXPECT_EQ(csv_field("say \"hi\""), "\"say \"\"hi\"\"\"");
  EXPECT_EQ(csv_field("two\nlines"), "\"two\nlines\"");
  EXPECT_EQ(csv_field("cr\r"), "\"cr\r\"");
  EXPECT_EQ(csv_row({"setting", "a,b", "", "1"}), "setting,\"a,b\",,1\n");
}

TEST(Csv, AggregateQuotesASweptValueWithAComma) {
  const SweepDesign d = parse_sweep(R"([sweep]
command = "assemble"
seed = 1
repetitions = 1
[base]
assembly.modules = 2
assembly.time = 0.1
[vary]
cpg.link_type = ["plain", "with,comma", "with \"quote\""]
)",
                                    "comma.toml");
  const std::string csv = sweep_aggregate_csv(d, {});
  std::istringstream in(csv);
  std::string header, row0, row1, row2;
  std::getline(in, header);
  std::getline(in, row0);
  std::getline(in, row1);
  std::getline(in, row2);
  EXPECT_EQ(header.rfind("setting,cpg.link_type,runs,", 0), 0u) << header;
  EXPECT_EQ(row0.rfind("0,plain,0,", 0), 0u) << row0;
  EXPECT_EQ(row1.rfind("1,\"with,comma\",0,", 0), 0u) << row1;
  EXPECT_EQ(row2.rfind("2,\"with \"\"quote\"\"\",0,", 0), 0u) << row2;
  // as many fields as the header once quoted fields are read as one
  auto fields = [](const std::string& line) {
    std::size_t n = 1;
    bool quoted = false;
    for (char c : line) {
      if (c == '"') quoted = !quoted;
      if (c == ',' && !quoted) ++n;
    }
    return n;
  };
  EXPECT_EQ(fields(row1), fields(header));
  EXPECT_EQ(fields(row2), fields(header));
}
