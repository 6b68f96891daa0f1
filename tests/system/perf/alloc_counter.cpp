// LD_PRELOAD heap-allocation counter for the allocation-free test of the service loops
// (tests/system/perf). Interposes malloc & co. and counts, per thread, the allocations made
// between SIGUSR1 (arm) and SIGUSR2 (disarm), so a test can open the window while a run is
// in its steady state (past start-up, before shutdown). At exit the process writes
// $UVMS_ALLOC_REPORT_DIR/<comm>.<pid>.json: per thread its name, allocations and bytes in
// the window, split into those Fast DDS / Fast CDR made (the innermost frame that is either
// the middleware's or the executable's is in libfastrtps or libfastcdr: its write path, its
// receive path) and the product's (that frame is the executable's: the service's own code,
// which since the steps run in the middleware's receive threads may lie under a Fast DDS
// frame), and the call stacks of the first allocations of each kind (module+offset and
// symbol, for addr2line). Forwarding goes to glibc's __libc_* entry points, so nothing
// is looked up with dlsym (which itself allocates).
#include <dlfcn.h>
#include <link.h>
#include <execinfo.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <cxxabi.h>

extern "C" {
void* __libc_malloc(size_t);
void* __libc_calloc(size_t, size_t);
void* __libc_realloc(void*, size_t);
void* __libc_memalign(size_t, size_t);
void __libc_free(void*);
}

namespace {

constexpr int kThreads = 512;
constexpr int kStacksPerThread = 4;
constexpr int kDepth = 24;

struct Stack {
  int depth = 0;
  void* frames[kDepth];
};

struct ThreadSlot {
  std::atomic<int> tid{0};
  std::atomic<std::uint64_t> count{0};
  std::atomic<std::uint64_t> bytes{0};
  std::atomic<std::uint64_t> dds_count{0};  ///< of count: with a Fast DDS / Fast CDR frame
  char name[16] = {0};
  std::atomic<int> stacks{0};
  Stack stack[kStacksPerThread];      ///< first product allocations
  std::atomic<int> dds_stacks{0};
  Stack dds_stack[kStacksPerThread];  ///< first Fast DDS allocations
};

// Address ranges of the middleware's modules, found once at start.
struct Range {
  std::uintptr_t lo = 0, hi = 0;
};
Range g_dds[8];
int g_dds_count = 0;
Range g_exe[8];  // the executable (the product's code: its libraries are static)
int g_exe_count = 0;

int collectDds(dl_phdr_info* info, size_t, void*) {
  const char* n = info->dlpi_name;
  const bool exe = n == nullptr || n[0] == '\0';
  const bool dds = !exe && (std::strstr(n, "libfastrtps") != nullptr || std::strstr(n, "libfastcdr") != nullptr);
  if (!exe && !dds) return 0;
  Range* ranges = exe ? g_exe : g_dds;
  int& count = exe ? g_exe_count : g_dds_count;
  for (int i = 0; i < info->dlpi_phnum && count < 8; ++i) {
    const auto& ph = info->dlpi_phdr[i];
    if (ph.p_type != PT_LOAD || (ph.p_flags & PF_X) == 0) continue;
    ranges[count].lo = info->dlpi_addr + ph.p_vaddr;
    ranges[count].hi = info->dlpi_addr + ph.p_vaddr + ph.p_memsz;
    ++count;
  }
  return 0;
}

bool within(std::uintptr_t a, const Range* r, int n) {
  for (int i = 0; i < n; ++i)
    if (a >= r[i].lo && a < r[i].hi) return true;
  return false;
}

// Fast DDS's allocation: the innermost frame that is the executable's or the middleware's is
// the middleware's (frames of libc, libstdc++ and this counter are skipped).
bool inDds(void* const* frames, int depth) {
  for (int d = 0; d < depth; ++d) {
    const auto a = reinterpret_cast<std::uintptr_t>(frames[d]);
    if (within(a, g_exe, g_exe_count)) return false;
    if (within(a, g_dds, g_dds_count)) return true;
  }
  return false;
}

ThreadSlot g_slots[kThreads];
std::atomic<bool> g_armed{false};
std::atomic<int> g_arm_count{0};
std::atomic<int> g_disarm_count{0};
std::atomic<std::uint64_t> g_overflow{0};
bool g_ready = false;  // set once the constructor ran (backtrace warmed up)
thread_local bool t_inside = false;

int gettid_() { return static_cast<int>(syscall(SYS_gettid)); }

ThreadSlot* slotFor(int tid) {
  unsigned h = static_cast<unsigned>(tid) * 2654435761u;
  for (int i = 0; i < kThreads; ++i) {
    ThreadSlot& s = g_slots[(h + static_cast<unsigned>(i)) % kThreads];
    int cur = s.tid.load(std::memory_order_acquire);
    if (cur == tid) return &s;
    if (cur == 0) {
      int expected = 0;
      if (s.tid.compare_exchange_strong(expected, tid)) {
        char path[64];
        std::snprintf(path, sizeof(path), "/proc/self/task/%d/comm", tid);
        if (FILE* f = std::fopen(path, "r")) {  // fopen allocates: t_inside is set
          if (std::fgets(s.name, sizeof(s.name), f) != nullptr)
            s.name[std::strcspn(s.name, "\n")] = '\0';
          std::fclose(f);
        }
        return &s;
      }
      if (expected == tid) return &s;
    }
  }
  return nullptr;
}

void note(std::size_t size) {
  if (!g_armed.load(std::memory_order_relaxed) || t_inside || !g_ready) return;
  t_inside = true;
  ThreadSlot* s = slotFor(gettid_());
  if (s == nullptr) {
    g_overflow.fetch_add(1);
  } else {
    s->count.fetch_add(1, std::memory_order_relaxed);
    s->bytes.fetch_add(size, std::memory_order_relaxed);
    Stack st;
    st.depth = backtrace(st.frames, kDepth);
    const bool dds = inDds(st.frames, st.depth);
    if (dds) s->dds_count.fetch_add(1, std::memory_order_relaxed);
    std::atomic<int>& n = dds ? s->dds_stacks : s->stacks;
    Stack* keep = dds ? s->dds_stack : s->stack;
    const int k = n.load(std::memory_order_relaxed);
    if (k < kStacksPerThread) {
      n.store(k + 1, std::memory_order_relaxed);
      keep[k] = st;
    }
  }
  t_inside = false;
}

void onSignal(int sig) {
  if (sig == SIGUSR1) {
    g_armed.store(true);
    g_arm_count.fetch_add(1);
  } else {
    g_armed.store(false);
    g_disarm_count.fetch_add(1);
  }
}

void writeFrame(FILE* f, void* addr) {
  Dl_info info{};
  if (dladdr(addr, &info) != 0 && info.dli_fname != nullptr) {
    const auto off = reinterpret_cast<std::uintptr_t>(addr) -
                     reinterpret_cast<std::uintptr_t>(info.dli_fbase);
    int status = 0;
    char* dem = info.dli_sname != nullptr ? abi::__cxa_demangle(info.dli_sname, nullptr, nullptr, &status) : nullptr;
    std::fprintf(f, "\"%s+0x%lx", info.dli_fname, static_cast<unsigned long>(off));
    const char* name = dem != nullptr ? dem : info.dli_sname;
    if (name != nullptr) {
      std::fputs(" ", f);
      for (const char* c = name; *c != '\0' && c - name < 200; ++c)
        if (*c != '"' && *c != '\\') std::fputc(*c, f);
    }
    std::fputs("\"", f);
    std::free(dem);
  } else {
    std::fprintf(f, "\"%p\"", addr);
  }
}

__attribute__((constructor)) void init() {
  void* frames[4];
  backtrace(frames, 4);  // loads libgcc_s now, not inside a counted malloc
  dl_iterate_phdr(collectDds, nullptr);
  struct sigaction sa {};
  sa.sa_handler = onSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGUSR1, &sa, nullptr);
  sigaction(SIGUSR2, &sa, nullptr);
  g_ready = true;
}

__attribute__((destructor)) void report() {
  const char* dir = std::getenv("UVMS_ALLOC_REPORT_DIR");
  if (dir == nullptr || *dir == '\0') return;
  g_armed.store(false);
  t_inside = true;
  char comm[32] = "unknown";
  if (FILE* c = std::fopen("/proc/self/comm", "r")) {
    if (std::fgets(comm, sizeof(comm), c) != nullptr) comm[std::strcspn(comm, "\n")] = '\0';
    std::fclose(c);
  }
  char path[4096], tmp[4200];
  std::snprintf(path, sizeof(path), "%s/%s.%d.json", dir, comm, static_cast<int>(getpid()));
  std::snprintf(tmp, sizeof(tmp), "%s.tmp", path);
  FILE* f = std::fopen(tmp, "w");
  if (f == nullptr) return;
  std::fprintf(f, "{\"process\": \"%s\", \"pid\": %d, \"armed\": %d, \"disarmed\": %d, "
               "\"untracked_threads_allocations\": %llu, \"threads\": [",
               comm, static_cast<int>(getpid()), g_arm_count.load(), g_disarm_count.load(),
               static_cast<unsigned long long>(g_overflow.load()));
  bool first = true;
  for (auto& s : g_slots) {
    const int tid = s.tid.load();
    if (tid == 0) continue;
    std::fprintf(f, "%s\n {\"tid\": %d, \"main\": %s, \"name\": \"%s\", \"allocations\": %llu, "
                 "\"bytes\": %llu, \"dds_allocations\": %llu, \"product_allocations\": %llu, ",
                 first ? "" : ",", tid, tid == getpid() ? "true" : "false", s.name,
                 static_cast<unsigned long long>(s.count.load()),
                 static_cast<unsigned long long>(s.bytes.load()),
                 static_cast<unsigned long long>(s.dds_count.load()),
                 static_cast<unsigned long long>(s.count.load() - s.dds_count.load()));
    first = false;
    auto stacks = [&](const char* key, const Stack* st, int n) {
      std::fprintf(f, "\"%s\": [", key);
      for (int k = 0; k < n; ++k) {
        std::fprintf(f, "%s[", k ? ", " : "");
        for (int d = 2; d < st[k].depth; ++d) {  // skip note() and the interposed call
          if (d > 2) std::fputs(", ", f);
          writeFrame(f, st[k].frames[d]);
        }
        std::fputs("]", f);
      }
      std::fputs("]", f);
    };
    stacks("stacks", s.stack, s.stacks.load());
    std::fputs(", ", f);
    stacks("dds_stacks", s.dds_stack, s.dds_stacks.load());
    std::fputs("}", f);
  }
  std::fputs("\n]}\n", f);
  std::fclose(f);
  std::rename(tmp, path);
}

}  // namespace

extern "C" {

void* malloc(size_t n) {
  note(n);
  return __libc_malloc(n);
}
void* calloc(size_t a, size_t b) {
  note(a * b);
  return __libc_calloc(a, b);
}
void* realloc(void* p, size_t n) {
  note(n);
  return __libc_realloc(p, n);
}
void free(void* p) { __libc_free(p); }
void* memalign(size_t align, size_t n) {
  note(n);
  return __libc_memalign(align, n);
}
void* aligned_alloc(size_t align, size_t n) {
  note(n);
  return __libc_memalign(align, n);
}
int posix_memalign(void** out, size_t align, size_t n) {
  note(n);
  void* p = __libc_memalign(align, n);
  if (p == nullptr) return 12;  // ENOMEM
  *out = p;
  return 0;
}
void* valloc(size_t n) {
  note(n);
  return __libc_memalign(static_cast<size_t>(sysconf(_SC_PAGESIZE)), n);
}

}  // extern "C"
