#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <algorithm>
#include <string>

#include <nlohmann/json.hpp>

namespace {

namespace fs = std::filesystem;
const std::string kExe = UVMS_SIM_EXE;
const std::string kPaper = std::string(UVMS_SOURCE_DIR) + "/config/paper.json";

int run(const std::string& args, const fs::path& err_file) {
  const std::string cmd = kExe + " " + args + " >/dev/null 2>" + err_file.string();
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::string text, line;
  while (std::getline(in, line)) text += line + "\n";
  return text;
}

fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() /
                     ("uvms_cli_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  return p;
}

TEST(UvmsSimCli, BadArgumentsAndConfigExitWithTwoAndOneLine) {
  const fs::path dir = scratch("bad");
  fs::create_directories(dir);
  const fs::path err = dir / "err.txt";
  EXPECT_EQ(run("paper --bogus", err), 2);
  EXPECT_NE(slurp(err).find("--bogus"), std::string::npos) << slurp(err);
  EXPECT_EQ(run("paper --log-level loud", err), 2);
  EXPECT_NE(slurp(err).find("--log-level"), std::string::npos) << slurp(err);

  nlohmann::json j;
  std::ifstream(kPaper) >> j;
  j["plant"]["link_mass"] = -3;
  const fs::path bad = dir / "bad.json";
  std::ofstream(bad) << j.dump();
  EXPECT_EQ(run("paper --scenario " + bad.string() + " --out " + (dir / "out").string(), err), 2);
  const std::string msg = slurp(err);
  EXPECT_NE(msg.find("plant.link_mass: must be a number > 0 (got -3)"), std::string::npos) << msg;
  EXPECT_EQ(std::count(msg.begin(), msg.end(), '\n'), 1) << msg;
  EXPECT_FALSE(fs::exists(dir / "out"));
  fs::remove_all(dir);
}

TEST(UvmsSimCli, PaperWritesAllOutputsAndReplacesTheFolder) {
  const fs::path dir = scratch("paper");
  const fs::path out = dir / "paper";
  fs::create_directories(out);
  std::ofstream(out / "stale.txt") << "old";
  ASSERT_EQ(run("paper --no-robustness --log-level warn --scenario " + kPaper + " --out " +
                    out.string(),
                dir / "err.txt"),
            0)
      << slurp(dir / "err.txt");
  EXPECT_FALSE(fs::exists(out / "stale.txt"));
  for (const char* f : {"mpc.csv", "rmpf.csv", "summary.json"}) EXPECT_TRUE(fs::exists(out / f)) << f;
  nlohmann::json summary;
  std::ifstream(out / "summary.json") >> summary;
  EXPECT_EQ(summary.at("scenario"), "paper_fig6");
  EXPECT_TRUE(summary.at("robustness").empty());
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++entries;
  EXPECT_EQ(entries, 2);  // paper/ and err.txt: no temp folders left behind
  fs::remove_all(dir);
}

}  // namespace
