#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include <uvms/app/io.hpp>

namespace uvms::io {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() /
                     ("uvms_io_test_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  return p;
}

sim::Sample randomSample(std::mt19937_64& rng, long k) {
  std::uniform_real_distribution<double> u(-1e3, 1e3);
  sim::Sample s;
  s.step = k;
  s.t = 0.001 * static_cast<double>(k);
  s.mode = k % 2 ? sim::Mode::kRmpf : sim::Mode::kMpc;
  s.weight = u(rng) / 1e3;
  for (Vec4* v : {&s.q, &s.qd, &s.q_d, &s.qd_d, &s.tau, &s.tau_mpc, &s.delta_est, &s.rho,
                  &s.u_fuzzy, &s.disturbance, &s.tau_applied})
    for (int i = 0; i < 4; ++i) (*v)[i] = u(rng) * std::pow(10.0, static_cast<double>(i * 5 - 8));
  s.held = k % 3 == 0;
  return s;
}

TEST(Csv, HeaderFormat) {
  const std::string h = csvHeader();
  EXPECT_EQ(h.rfind("step,t,mode,weight,q_x,q_z,q_pitch,q_link,qd_x,", 0), 0u);
  EXPECT_NE(h.find(",ref_x,"), std::string::npos);
  EXPECT_NE(h.find(",refd_link,tau_x,"), std::string::npos);
  EXPECT_NE(h.find(",tau_mpc_x,"), std::string::npos);
  EXPECT_NE(h.find(",dest_x,"), std::string::npos);
  EXPECT_NE(h.find(",rho_x,"), std::string::npos);
  EXPECT_NE(h.find(",ufz_x,"), std::string::npos);
  EXPECT_NE(h.find(",dist_link,taua_x,"), std::string::npos);
  EXPECT_EQ(h.substr(h.size() - 15), ",taua_link,held");
}

TEST(Csv, RoundTripIsLossless) {
  const fs::path dir = scratch("roundtrip");
  fs::create_directories(dir);
  const std::string path = (dir / "run.csv").string();
  std::mt19937_64 rng(1234);
  std::vector<sim::Sample> written;
  {
    CsvWriter w(path);
    for (long k = 0; k < 300; ++k) {
      written.push_back(randomSample(rng, k));
      w.consume(written.back());
    }
    EXPECT_FALSE(fs::exists(path));  // nothing visible before commit
    w.commit();
  }
  ASSERT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".tmp"));
  const std::vector<sim::Sample> back = readCsv(path);
  ASSERT_EQ(back.size(), written.size());
  for (std::size_t k = 0; k < back.size(); ++k) {
    EXPECT_EQ(back[k].step, written[k].step);
    EXPECT_EQ(back[k].t, written[k].t);
    EXPECT_EQ(back[k].mode, written[k].mode);
    EXPECT_EQ(back[k].weight, written[k].weight);
    EXPECT_EQ(back[k].q, written[k].q);
    EXPECT_EQ(back[k].qd_d, written[k].qd_d);
    EXPECT_EQ(back[k].tau_mpc, written[k].tau_mpc);
    EXPECT_EQ(back[k].u_fuzzy, written[k].u_fuzzy);
    EXPECT_EQ(back[k].disturbance, written[k].disturbance);
    EXPECT_EQ(back[k].tau_applied, written[k].tau_applied);
    EXPECT_EQ(back[k].held, written[k].held);
  }
  fs::remove_all(dir);
}

TEST(Csv, NoFileLeftWithoutCommit) {
  const fs::path dir = scratch("abandon");
  fs::create_directories(dir);
  const std::string path = (dir / "run.csv").string();
  {
    CsvWriter w(path);
    std::mt19937_64 rng(1);
    w.consume(randomSample(rng, 0));
    // destroyed without commit, as when a run throws
  }
  EXPECT_TRUE(fs::is_empty(dir));
  EXPECT_THROW(CsvWriter((dir / "missing" / "run.csv").string()), std::runtime_error);
  fs::remove_all(dir);
}

TEST(Csv, MalformedFileIsRejected) {
  const fs::path dir = scratch("malformed");
  fs::create_directories(dir);
  const std::string path = (dir / "bad.csv").string();
  {
    std::ofstream out(path);
    out << csvHeader() << "\n1,0.5,mpc,0\n";
  }
  EXPECT_THROW((void)readCsv(path), std::runtime_error);
  fs::remove_all(dir);
}

TEST(OutputDir, ReplacesOnlyOnCommit) {
  const fs::path out = scratch("outdir");
  fs::create_directories(out);
  { std::ofstream(out / "old.txt") << "old"; }
  {
    OutputDir dir(out.string());
    writeFileAtomic(dir.file("new.txt"), "new");
    // abandoned: the old folder must survive untouched, the temp folder must go
  }
  EXPECT_TRUE(fs::exists(out / "old.txt"));
  EXPECT_FALSE(fs::exists(out / "new.txt"));
  int siblings = 0;
  for (const auto& e : fs::directory_iterator(out.parent_path()))
    siblings += e.path().filename().string().rfind(out.filename().string(), 0) == 0;
  EXPECT_EQ(siblings, 1);
  {
    OutputDir dir(out.string());
    writeFileAtomic(dir.file("new.txt"), "new");
    dir.commit();
  }
  EXPECT_FALSE(fs::exists(out / "old.txt"));
  std::ifstream in(out / "new.txt");
  std::string text;
  in >> text;
  EXPECT_EQ(text, "new");
  fs::remove_all(out);
}

TEST(Summary, ContainsRunsClaimsComparisonAndRobustness) {
  sim::Scenario s;
  s.name = "unit";
  sim::PaperReport report;
  sim::ComparisonResult& r = report.comparison;
  r.mpc.link_rmse_after_switch = 0.2;
  r.rmpf.link_rmse_after_switch = 0.01;
  for (int i = 0; i < 4; ++i) {
    r.mpc.axes[i].rmse = 1.0;
    r.rmpf.axes[i].rmse = 0.5 + 0.2 * i;  // link: 1.1, worse than MPC
  }
  r.claims = sim::evaluateClaims(r.mpc, r.rmpf, s.claims);
  report.robustness.push_back({"shape", "step", r});
  const nlohmann::json j = summaryJson(s, report);
  EXPECT_EQ(j.at("scenario"), "unit");
  EXPECT_EQ(j.at("runs").at("mpc").at("link_rmse_after_switch"), 0.2);
  EXPECT_TRUE(j.at("runs").at("rmpf").at("axes").at("pitch").contains("total_variation"));
  EXPECT_TRUE(j.at("runs").at("rmpf").at("axes").at("pitch").at("damping_ratio").is_null());
  EXPECT_EQ(j.at("claims").size(), 2u);
  EXPECT_DOUBLE_EQ(j.at("comparison").at("rmse_ratio").at("z").get<double>(), 0.7);
  EXPECT_DOUBLE_EQ(j.at("comparison").at("link_rmse_after_switch_ratio").get<double>(), 0.05);
  EXPECT_FALSE(j.at("comparison").at("rmpf_rmse_at_most_mpc_every_axis").get<bool>());
  EXPECT_EQ(j.at("robustness").at(0).at("name"), "step");
  EXPECT_EQ(j.at("robustness").at(0).at("claims").size(), 2u);
  EXPECT_FALSE(j.contains("sweep"));  // not run: not reported
}

}  // namespace
}  // namespace uvms::io
