// The one option/environment parser: strict numbers, the QoS file rule, the domain.
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include <uvms/runtime/options.hpp>
#include <uvms/runtime/qos.hpp>

namespace {

using uvms::runtime::UsageError;

std::string messageOf(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const UsageError& e) {
    return e.what();
  }
  return "";
}

TEST(RuntimeOptions, WholeNumbersAreDecimalDigitsOnlyWithinTheirRange) {
  using uvms::runtime::parseUnsigned;
  EXPECT_EQ(parseUnsigned("--domain", "0", 0, 232), 0u);
  EXPECT_EQ(parseUnsigned("--domain", "232", 0, 232), 232u);
  for (const char* bad : {"0x10", "-1", "1e3", "", " 5", "5 ", "+5", "1.0", "99999999999999999999999"})
    EXPECT_NE(messageOf([&] { parseUnsigned("--domain", bad, 0, 232); }).find("--domain: must be a whole number 0..232"),
              std::string::npos)
        << bad;
  EXPECT_NE(messageOf([&] { parseUnsigned("--domain", "233", 0, 232); }).find("(got 233)"), std::string::npos);
}

TEST(RuntimeOptions, NumbersAreDecimalAndFinite) {
  using uvms::runtime::parseNumber;
  EXPECT_DOUBLE_EQ(parseNumber("--rate-hz", "1000", 0.0, 1e5, true), 1000.0);
  EXPECT_DOUBLE_EQ(parseNumber("--rate-hz", "2.5e2", 0.0, 1e5, true), 250.0);
  for (const char* bad : {"inf", "nan", "0x10", "1e400", "", "1,5", "10Hz"})
    EXPECT_NE(messageOf([&] { parseNumber("--rate-hz", bad, 0.0, 1e5, true); }).find("--rate-hz: must be a decimal"),
              std::string::npos)
        << bad;
  EXPECT_FALSE(messageOf([&] { parseNumber("--rate-hz", "0", 0.0, 1e5, true); }).empty());  // open lower bound
  EXPECT_TRUE(messageOf([&] { parseNumber("--ready-timeout", "0", 0.0, 3600.0); }).empty());
}

TEST(RuntimeOptions, TheDomainComesFromTheOptionElseTheEnvironmentStrictly) {
  ::setenv("UVMS_DDS_DOMAIN", "17", 1);
  EXPECT_EQ(uvms::runtime::resolveDomain(""), 17u);
  EXPECT_EQ(uvms::runtime::resolveDomain("3"), 3u);
  ::setenv("UVMS_DDS_DOMAIN", "0x11", 1);
  EXPECT_NE(messageOf([] { uvms::runtime::resolveDomain(""); }).find("UVMS_DDS_DOMAIN: must be a whole number"),
            std::string::npos);
  ::unsetenv("UVMS_DDS_DOMAIN");
  EXPECT_EQ(uvms::runtime::resolveDomain(""), 0u);
}

TEST(RuntimeQos, ATransportChoiceBringsTheEndpointProfilesOfItsFolder) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("uvms_qos_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "endpoints.xml") << "<dds/>";
  std::ofstream(dir / "mine.xml") << "<dds/>";
  const auto files = uvms::runtime::withEndpointFiles({(dir / "mine.xml").string()});
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(files[0], (dir / "endpoints.xml").string());
  // Named explicitly: as given, nothing added.
  const std::vector<std::string> both = {(dir / "endpoints.xml").string(), (dir / "mine.xml").string()};
  EXPECT_EQ(uvms::runtime::withEndpointFiles(both), both);
  EXPECT_EQ(uvms::runtime::splitQosList("a.xml,b.xml", "--qos"), (std::vector<std::string>{"a.xml", "b.xml"}));
  EXPECT_NE(messageOf([] { uvms::runtime::splitQosList("a.xml,,b.xml", "--qos"); }).find("empty file name"),
            std::string::npos);
  EXPECT_NE(messageOf([&] { uvms::runtime::resolveQos((dir / "missing.xml").string()); }).find("not found"),
            std::string::npos);
  fs::remove_all(dir);
}

TEST(RuntimeOptions, PerVehicleFilesReplaceEveryId) {
  EXPECT_EQ(uvms::runtime::forVehicle("out/vehicle-{id}/{id}.csv", 12), "out/vehicle-12/12.csv");
  EXPECT_EQ(uvms::runtime::forVehicle("plain", 3), "plain");
}

}  // namespace
