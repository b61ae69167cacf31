// The bad-input corpus (data/bad/MANIFEST.tsv): every case run through the command line must exit with code 2,
// print exactly one message on stderr (one line, naming the problem in the manifest's words) and nothing on
// stdout, and leave no output behind: the --out folder absent, or a folder given to it unchanged.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli_run.hpp"

namespace fs = std::filesystem;

namespace {

const fs::path kSource = MODLOCO_SOURCE_DIR;
const fs::path kBad = kSource / "data" / "bad";

struct BadCase {
  std::string name, setup, args;
  std::vector<std::string> words;
};

// gtest prints a parameter's name instead of its bytes
void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name; }

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> v;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, sep);) v.push_back(item);
  return v;
}

std::vector<BadCase> load_manifest() {
  std::vector<BadCase> cases;
  std::ifstream in(kBad / "MANIFEST.tsv");
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    const auto f = split(line, '\t');
    if (f.size() != 4) continue;  // the ManifestIsWellFormed test reports it
    cases.push_back({f[0], f[1], f[2], split(f[3], ';')});
  }
  return cases;
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (std::size_t p = 0; (p = s.find(from, p)) != std::string::npos; p += to.size()) s.replace(p, from.size(), to);
  return s;
}

// every regular file below `root`, with its bytes (a sparse file the setup made beyond an input limit: its size)
std::map<std::string, std::string> snapshot(const fs::path& root) {
  std::map<std::string, std::string> m;
  if (!fs::exists(root)) return m;
  for (const auto& e : fs::recursive_directory_iterator(root)) {
    const bool large = e.is_regular_file() && e.file_size() > (64u << 20);
    m[fs::relative(e.path(), root).string() + (e.is_directory() ? "/" : "")] =
        !e.is_regular_file() ? "" : large ? "size " + std::to_string(e.file_size()) : modloco::test::slurp(e.path());
  }
  return m;
}

std::string test_name(const std::string& name) {
  std::string n;
  for (char c : name) n += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return n;
}

class BadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadInput, ExitsTwoWithOneMessageAndNoOutput) {
  const BadCase& c = GetParam();
  const fs::path dir = modloco::test::scratch("modloco_bad_input", test_name(c.name));
  fs::create_directories(dir);
  const fs::path out = dir / "out";
  auto expand = [&](std::string s) {
    s = replace_all(s, "{bad}", kBad.string());
    s = replace_all(s, "{src}", kSource.string());
    s = replace_all(s, "{tmp}", dir.string());
    return replace_all(s, "{out}", out.string());
  };
  // made at test time: what git cannot hold (a directory in a file's place) or should not (a 3 MB file)
  const auto setup = split(c.setup, ' ');
  if (setup[0] == "mkdir") {
    fs::create_directories(expand(setup.at(1)));
  } else if (setup[0] == "copy") {
    fs::copy(kBad / setup.at(1), out, fs::copy_options::recursive);
  } else if (setup[0] == "gen-million") {
    std::string doc =
        "{\"format\": \"modloco-world\", \"version\": 1, \"time\": 0.0, \"steps\": 0, \"ode_seed\": 0, "
        "\"exploded\": false, \"explosion\": \"\", \"docks\": [], \"modules\": [";
    for (int i = 0; i < 1000000; ++i) doc += i ? ",{}" : "{}";
    modloco::test::write_text(expand(setup.at(1)), doc + "]}\n");
  } else if (setup[0] == "mkfifo") {  // a named pipe nobody writes to: reading it would wait forever
    ASSERT_EQ(::mkfifo(expand(setup.at(1)).c_str(), 0644), 0);
  } else if (setup[0] == "sparse") {  // a file of that many bytes, none of them written to the disk
    std::ofstream(expand(setup.at(1))).close();
    fs::resize_file(expand(setup.at(1)), std::stoull(setup.at(2)));
  } else {
    ASSERT_EQ(c.setup, "-") << "unknown setup";
  }
  const auto before = snapshot(dir);
  const auto corpus_before = snapshot(kBad);

  const fs::path io = dir.parent_path() / (test_name(c.name) + ".io");
  const auto r = modloco::test::run_cli_split(expand(c.args), io);
  fs::remove_all(io);
  SCOPED_TRACE("modloco " + expand(c.args) + "\nstderr: " + r.err + "\nstdout: " + r.out);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.out, "");
  std::vector<std::string> lines;
  for (const auto& l : split(r.err, '\n'))
    if (!l.empty()) lines.push_back(l);
  ASSERT_EQ(lines.size(), 1u) << "expected exactly one message";
  EXPECT_EQ(lines[0].rfind("modloco: ", 0), 0u);
  for (const auto& w : c.words) EXPECT_NE(lines[0].find(w), std::string::npos) << "the message does not say '" << w << "'";

  // nothing written: the case's folder holds what the setup made, and no more (a run folder's lock is taken
  // before the folder is read and removed when the command ends; a .lock left by a crash would be ignored here)
  auto after = snapshot(dir);
  if (!before.count("out/.lock")) after.erase("out/.lock");
  EXPECT_EQ(after, before) << "files were made or changed";
  EXPECT_EQ(snapshot(kBad), corpus_before) << "the corpus itself changed";
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Corpus, BadInput, ::testing::ValuesIn(load_manifest()),
                         [](const ::testing::TestParamInfo<BadCase>& i) {
                           return std::to_string(i.index) + "_" + test_name(i.param.name);
                         });

TEST(BadInputCorpus, ManifestIsWellFormedAndCoversTheCorpus) {
  std::ifstream in(kBad / "MANIFEST.tsv");
  ASSERT_TRUE(in) << "data/bad/MANIFEST.tsv missing";
  int rows = 0;
  std::string all;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    EXPECT_EQ(split(line, '\t').size(), 4u) << "not 4 tab-separated fields: " << line;
    ++rows;
    all += line + "\n";
  }
  EXPECT_GE(rows, 30);
  // every file of the corpus is used by some case
  for (const auto& e : fs::directory_iterator(kBad)) {
    const std::string n = e.path().filename().string();
    if (n == "MANIFEST.tsv" || n == "README.md" || n == "make_corpus.py") continue;
    EXPECT_NE(all.find(n), std::string::npos) << n << " is in data/bad but no case uses it";
  }
}

}  // namespace
