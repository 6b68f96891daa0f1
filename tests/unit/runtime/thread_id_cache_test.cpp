// The per-thread answer to syscall(SYS_gettid) that Fast DDS's debug checks call
// (thread_id_cache.hpp): the kernel's id in every thread, a forked child's own id, and
// every other system call passed through unchanged.
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <thread>

#include <gtest/gtest.h>

#include <uvms/runtime/thread_id_cache.hpp>

namespace {

long cachedTid() { return syscall(SYS_gettid); }

TEST(ThreadIdCache, IsTheSyscallFastDdsBindsTo) { EXPECT_TRUE(uvms::runtime::threadIdCacheActive()); }

TEST(ThreadIdCache, AnswersEachThreadWithItsOwnKernelId) {
  EXPECT_EQ(cachedTid(), ::gettid());
  EXPECT_EQ(cachedTid(), ::gettid());  // the cached answer
  long in_thread = 0, kernel_in_thread = 0;
  std::thread t([&] {
    in_thread = cachedTid();
    kernel_in_thread = ::gettid();
  });
  t.join();
  EXPECT_EQ(in_thread, kernel_in_thread);
  EXPECT_NE(in_thread, cachedTid());
}

TEST(ThreadIdCache, AForkedChildGetsItsOwnIdNotItsParents) {
  const long parent = cachedTid();  // cached before the fork
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) _exit(cachedTid() == ::gettid() && cachedTid() != parent ? 0 : 1);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
}

TEST(ThreadIdCache, PassesEveryOtherCallThrough) {
  EXPECT_EQ(syscall(SYS_getpid), ::getpid());
  EXPECT_EQ(syscall(SYS_getppid), ::getppid());
  EXPECT_EQ(syscall(SYS_close, -1), -1);  // arguments reach the kernel: EBADF
  EXPECT_EQ(errno, EBADF);
}

}  // namespace
