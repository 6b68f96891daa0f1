// What a run leaves in /dev/shm and what may be removed: only the files of dead processes
// (no lock held), never a live one's. Fake files in a scratch folder, locks held by this
// process standing in for a live peer.
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/file.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include <uvms/runtime/participant_slot.hpp>
#include <uvms/runtime/shm.hpp>

namespace {

namespace fs = std::filesystem;

class Scratch {
 public:
  Scratch() : dir_(fs::temp_directory_path() / ("uvms_shm_" + std::to_string(::getpid()))) {
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  ~Scratch() {
    for (int fd : locks_) ::close(fd);
    fs::remove_all(dir_);
  }
  void file(const std::string& name) { std::ofstream(dir_ / name) << "x"; }
  void lock(const std::string& name) {
    file(name);
    const int fd = ::open((dir_ / name).c_str(), O_RDONLY);
    ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
    locks_.push_back(fd);
  }
  std::string dir() const { return dir_.string(); }
  bool has(const std::string& name) const { return fs::exists(dir_ / name); }

 private:
  fs::path dir_;
  std::vector<int> locks_;
};

TEST(RuntimeShm, OnlyFilesWhoseLockNobodyHoldsAreTheDeadProcesses) {
  Scratch s;
  // Domain 3's ports are 8150..8399. A live participant's segment and port (locked) ...
  s.lock("fastrtps_0123456789abcdef_el");
  s.file("fastrtps_0123456789abcdef");
  s.lock("fastrtps_port8161_el");
  s.file("fastrtps_port8161");
  s.file("sem.fastrtps_port8161_mutex");
  // ... a killed one's (lock files left, nobody holds them) ...
  s.file("fastrtps_fedcba9876543210_el");
  s.file("fastrtps_fedcba9876543210");
  s.file("fastrtps_port8163_el");
  s.file("fastrtps_port8163");
  s.file("sem.fastrtps_port8163_mutex");
  // ... another domain's dead port (not this run's to touch) ...
  s.file("fastrtps_port7413_el");
  s.file("fastrtps_port7413");
  // ... and participant-id claims of domain 3: one held, one left by a kill.
  s.lock("uvms_participant_3_0.lock");
  s.file("uvms_participant_3_1.lock");
  const auto all = uvms::shm::runFiles(s.dir());
  const auto mine = uvms::shm::ofDomain(all, 3);
  EXPECT_EQ(std::count(mine.begin(), mine.end(), "fastrtps_port7413"), 0);
  const auto dead = uvms::shm::leftByDeadProcesses(mine, s.dir());
  EXPECT_EQ(dead, (std::vector<std::string>{"fastrtps_fedcba9876543210", "fastrtps_fedcba9876543210_el",
                                            "fastrtps_port8163", "fastrtps_port8163_el",
                                            "sem.fastrtps_port8163_mutex", "uvms_participant_3_1.lock"}));
  const auto removed = uvms::shm::removeLeftovers(3, s.dir());
  EXPECT_EQ(removed, dead);
  for (const char* live : {"fastrtps_0123456789abcdef", "fastrtps_port8161", "sem.fastrtps_port8161_mutex",
                           "uvms_participant_3_0.lock", "fastrtps_port7413"})
    EXPECT_TRUE(s.has(live)) << live;
}

TEST(RuntimeShm, AClaimOfThisProcessIsNeverRemovedAndItsReleaseLeavesNothing) {
  Scratch s;
  const auto claim = uvms::runtime::claimParticipantId(s.dir(), 4, 2);
  ASSERT_GE(claim.fd, 0);
  EXPECT_TRUE(uvms::shm::removeLeftovers(4, s.dir()).empty());
  uvms::runtime::releaseParticipantClaim(claim);
  EXPECT_TRUE(uvms::shm::runFiles(s.dir()).empty());
}

// A segment's name ties it to no domain: a launcher blames a dead segment on its run only
// when one of its processes was seen mapping it (another run's killed process leaves some
// too); port files and claims of its domain are always its own.
TEST(RuntimeShm, ASegmentIsARunsLeftoverOnlyIfOneOfItsProcessesMappedIt) {
  const std::string ours = "fastrtps_uvmstest" + std::to_string(::getpid());
  const std::string path = "/dev/shm/" + ours;
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT, 0600);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::ftruncate(fd, 4096), 0);
  void* map = ::mmap(nullptr, 4096, PROT_READ, MAP_SHARED, fd, 0);
  ASSERT_NE(map, MAP_FAILED);
  const std::set<std::string> mapped = uvms::shm::segmentsMappedBy(::getpid());
  ::munmap(map, 4096);
  ::close(fd);
  ::unlink(path.c_str());
  EXPECT_EQ(mapped.count(ours), 1u);
  EXPECT_TRUE(uvms::shm::segmentsMappedBy(-1).empty());

  const std::vector<std::string> dead = {ours, ours + "_el", "fastrtps_0f5d2112f331574d",
                                         "fastrtps_0f5d2112f331574d_el", "fastrtps_port7411", "fastrtps_port7411_el",
                                         "uvms_participant_0_1"};
  const std::vector<std::string> expected = {ours, ours + "_el", "fastrtps_port7411", "fastrtps_port7411_el",
                                             "uvms_participant_0_1"};
  EXPECT_EQ(uvms::shm::attributable(dead, mapped), expected);
}

}  // namespace
