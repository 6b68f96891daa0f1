// The bound on a process's DDS teardown (teardown_watchdog.hpp): a teardown that ends in
// time leaves the process alone; one that hangs ends it with the code it was given. A
// command's BoundedExit is armed by its return, before its locals are destroyed.
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include <gtest/gtest.h>

#include <uvms/runtime/teardown_watchdog.hpp>

namespace {

using namespace std::chrono_literals;

/// Runs body in a forked child; its exit status (-1 if it did not exit normally).
template <typename F>
int inChild(F body) {
  const pid_t pid = fork();
  if (pid == 0) {
    body();
    _exit(0);
  }
  int status = 0;
  if (pid < 0 || waitpid(pid, &status, 0) != pid || !WIFEXITED(status)) return -1;
  return WEXITSTATUS(status);
}

TEST(TeardownWatchdog, ATeardownThatEndsInTimeLeavesTheProcessAlone) {
  EXPECT_EQ(inChild([] {
              uvms::runtime::TeardownWatchdog bound(2000ms, 42);
              std::this_thread::sleep_for(50ms);
            }),
            0);
}

TEST(TeardownWatchdog, AHangingTeardownEndsTheProcessWithItsExitCode) {
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(inChild([] {
              uvms::runtime::TeardownWatchdog bound(200ms, 42);
              std::this_thread::sleep_for(30s);  // the deadlock
            }),
            42);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 10s);
}

/// A local whose destructor stands for a deletion that hangs (or not).
struct Entity {
  std::chrono::milliseconds hang;
  ~Entity() { std::this_thread::sleep_for(hang); }
};

uvms::runtime::BoundedExit command(std::chrono::milliseconds hang) {
  const Entity reader{hang};
  return {7, 200ms};
}

TEST(BoundedExit, ACommandsHangingLocalsEndTheProcessWithTheCodeItReturned) {
  EXPECT_EQ(inChild([] { (void)command(30s).code(); }), 7);
}

TEST(BoundedExit, ACommandWhoseLocalsGoInTimeReturnsItsCode) {
  EXPECT_EQ(inChild([] { _exit(command(20ms).code() == 7 ? 0 : 1); }), 0);
}

}  // namespace
