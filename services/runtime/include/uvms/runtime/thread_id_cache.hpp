#pragma once
/// @file Fast DDS 2.9.1 as Debian builds it (without NDEBUG) checks in every WriterProxy
/// operation that the calling thread holds the reader's mutex, asking the kernel for the
/// thread id each time (syscall(SYS_gettid)): a system call per reader operation, more
/// than half of all CPU at 64 vehicles. thread_id_cache.cpp defines `syscall` in every
/// executable linking uvms::runtime and answers SYS_gettid from a per-thread cache (reset
/// in a forked child); every other number goes to the C library's syscall unchanged.
/// docs/performance.md, "Choices".

namespace uvms::runtime {

/// Whether the process-wide `syscall` symbol, the one Fast DDS's calls bind to, is ours
/// (the executable exports it: services/runtime/CMakeLists.txt).
bool threadIdCacheActive();

}  // namespace uvms::runtime
