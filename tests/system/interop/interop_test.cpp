// Interoperability with another vendor: a Cyclone DDS reader (C, types from idl/uvms.idl by
// Cyclone's idlc) receives PlantState and ActuatorCommand from the real Fast DDS services
// of a short real-time run, and what it received equals the launcher's recording of the same
// step, to the last bit (%.17g on both sides): every state; every command, except where the
// realtime recorder held the previous row's command (a step whose command came too late).
// Realtime, not lockstep: a lockstep plant starts at its 6th matched PlantState reader, and
// the Cyclone reader could be that 6th before the recorder is.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <uvms/app/io.hpp>

#include "process_util.hpp"
#include <uvms/testing/domains.hpp>

namespace {

namespace fs = std::filesystem;
using namespace uvms::test;

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> f;
  std::stringstream ss(line);
  std::string x;
  while (std::getline(ss, x, ',')) f.push_back(x);
  return f;
}

TEST(CycloneInterop, CycloneReaderGetsTheRecordedStatesAndCommands) {
  const fs::path dir = fs::path(UVMS_INTEROP_WORK_DIR) / ("cyclone_" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const int domain = uvms::testing::domain();
  setenv("UVMS_DDS_DOMAIN", std::to_string(domain).c_str(), 1);

  // 3 s of the paper scenario in RMPF: every command field is exercised, the run is short.
  nlohmann::json scenario = nlohmann::json::parse(slurp(UVMS_PAPER_JSON));
  scenario["duration"] = 3.0;
  scenario["link_switch_time"] = 1.5;
  scenario["pitch_window"] = 1.5;
  const double dt = scenario["dt"].get<double>();
  const long steps = std::lround(3.0 / dt);
  const std::string scenario_file = (dir / "scenario.json").string();
  std::ofstream(scenario_file) << scenario.dump(2);

  const std::string reader_log = (dir / "cyclone.log").string();
  const std::string reader_csv = (dir / "cyclone.csv").string();
  Proc reader = spawn({UVMS_CYCLONE_READER, "--domain", std::to_string(domain), "--dt",
                       std::to_string(dt), "--final-step", std::to_string(steps), "--timeout",
                       "150", "--out", reader_csv},
                      reader_log);
  ASSERT_GT(reader.pid, 0);
  // The plant starts 1 s late so Cyclone has discovered the Fast DDS participants before the
  // first (volatile) state is written.
  const std::string run_dir = (dir / "run").string();
  Proc launch = spawn({UVMS_LAUNCH, "run", "--scenario", scenario_file, "--out", run_dir,
                       "--clock", "realtime", "--mode-plan", "0:rmpf", "--domain",
                       std::to_string(domain), "--late",
                       "plant:1", "--timeout", "140"},
                      (dir / "launch.log").string());
  ASSERT_GT(launch.pid, 0);
  const int launch_rc = waitFor(launch, 150.0);
  const int reader_rc = waitFor(reader, 20.0);
  ASSERT_EQ(launch_rc, 0) << slurp((dir / "launch.log").string());
  ASSERT_EQ(reader_rc, 0) << slurp(reader_log);

  const std::vector<uvms::sim::Sample> rows = uvms::io::readCsv(run_dir + "/run.csv");
  ASSERT_GT(rows.size(), 100u);
  std::map<long, std::size_t> row_of;  // realtime rows may skip a step
  for (std::size_t i = 0; i < rows.size(); ++i) row_of[rows[i].step] = i;
  std::ifstream in(reader_csv);
  std::string line;
  long states = 0, commands = 0, commands_equal = 0;
  while (std::getline(in, line)) {
    const auto f = split(line);
    ASSERT_GE(f.size(), 11u) << line;
    const long step = std::stol(f[1]);
    const auto it = row_of.find(step);
    if (it == row_of.end()) continue;  // the final state, or a step without a row
    const auto& r = rows[it->second];
    EXPECT_EQ(std::stod(f[2]), r.t) << line;
    if (f[0] == "state") {
      for (int i = 0; i < 4; ++i) {
        EXPECT_EQ(std::stod(f[3 + i]), r.q[i]) << "q[" << i << "] " << line;
        EXPECT_EQ(std::stod(f[7 + i]), r.qd[i]) << "qd[" << i << "] " << line;
      }
      ++states;
      continue;
    }
    ASSERT_EQ(f[0], "command");
    ASSERT_EQ(f.size(), 14u) << line;
    ++commands;
    bool equal = std::stod(f[12]) == r.weight;
    for (int i = 0; i < 4; ++i)
      equal = equal && std::stod(f[3 + i]) == r.tau[i] && std::stod(f[7 + i]) == r.tau_mpc[i];
    if (equal) {
      ++commands_equal;
    } else {
      // Only a held row may differ: it repeats the previous row's command.
      ASSERT_GT(it->second, 0u) << line;
      EXPECT_EQ(r.tau, rows[it->second - 1].tau) << "command differs and was not held: " << line;
    }
  }
  RecordProperty("cyclone_commands_equal", std::to_string(commands_equal));
  // Cyclone may match the plant's writer after its first steps (volatile: missed), and a
  // loaded machine skips commands in realtime: the counts only make sure there was plenty
  // to compare; the equalities above are the test.
  EXPECT_GE(states, static_cast<long>(rows.size()) / 3) << slurp(reader_log);
  EXPECT_GE(commands, static_cast<long>(rows.size()) / 4) << slurp(reader_log);
  EXPECT_GT(commands_equal, commands / 2);
  RecordProperty("cyclone_states", std::to_string(states));
  RecordProperty("cyclone_commands", std::to_string(commands));
  if (!HasFailure()) fs::remove_all(dir);
}

}  // namespace
