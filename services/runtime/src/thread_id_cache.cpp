// The per-thread answer to syscall(SYS_gettid) (thread_id_cache.hpp). The dynamic linker
// binds libfastrtps's PLT call of `syscall` to this definition, which the executable
// exports with --export-dynamic-symbol=syscall, as fastdds_security_fixes.cpp does.
#include <uvms/runtime/thread_id_cache.hpp>

#include <dlfcn.h>
#include <pthread.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cstdarg>

namespace {

using SyscallFn = long (*)(long, ...);

// A forked child keeps the forking thread's cache but has a new id: each fork starts a new
// generation, and a cached id of an older one is asked for again.
std::atomic<unsigned> g_generation{1};
void onForkChild() { g_generation.fetch_add(1, std::memory_order_relaxed); }

// Looked up once before main (not from inside a call, which may come from a signal handler).
SyscallFn g_libc_syscall = nullptr;
__attribute__((constructor)) void initThreadIdCache() {
  g_libc_syscall = reinterpret_cast<SyscallFn>(dlsym(RTLD_NEXT, "syscall"));
  pthread_atfork(nullptr, nullptr, &onForkChild);
}

}  // namespace

extern "C" long syscall(long number, ...) noexcept {
  if (number == SYS_gettid) {
    thread_local long tid = 0;
    thread_local unsigned generation = 0;
    const unsigned now = g_generation.load(std::memory_order_relaxed);
    if (tid == 0 || generation != now) {
      tid = ::gettid();
      generation = now;
    }
    return tid;
  }
  // The C library's syscall takes the number and six register arguments; reading six is
  // what it does too, whatever the caller passed.
  va_list ap;
  va_start(ap, number);
  long a[6];
  for (long& x : a) x = va_arg(ap, long);
  va_end(ap);
  SyscallFn real = g_libc_syscall != nullptr ? g_libc_syscall
                                             : reinterpret_cast<SyscallFn>(dlsym(RTLD_NEXT, "syscall"));
  return real(number, a[0], a[1], a[2], a[3], a[4], a[5]);
}

namespace uvms::runtime {

bool threadIdCacheActive() {
  return dlsym(RTLD_DEFAULT, "syscall") == reinterpret_cast<void*>(static_cast<SyscallFn>(&::syscall));
}

}  // namespace uvms::runtime
