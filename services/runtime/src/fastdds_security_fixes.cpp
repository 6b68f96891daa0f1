// Two defects of Fast DDS 2.9.1's builtin security (Debian 12's only release), worked around
// by defining three of its exported functions in our own executables (docs/security.md,
// "Fast DDS 2.9.1 defects"). The dynamic linker binds the library's internal calls (they
// go through its PLT) to the executable's definition, which is exported with
// --export-dynamic-symbol (services/runtime/CMakeLists.txt); each one forwards to the
// library's own code, found with dlsym(RTLD_NEXT).
//
// 1. Discovery race. SecurityManager::match_builtin_endpoints and
//    match_builtin_key_exchange_endpoints fill member proxy objects (temp_*_proxy_data_)
//    without a lock, and each receive thread (UDP multicast, UDP unicast, SHM) that sees a
//    new participant calls them. Two at once corrupt the pairing with one remote
//    participant: its handshake or key exchange never happens and that pair stays deaf for
//    the whole run (or an assertion aborts the process). Fixed upstream in 2.9.2
//    ("Replaced SecurityManager temporary ProxyDatas with ProxyPools", #3373). Here each
//    function runs under its own mutex; two mutexes, not one, because a key-exchange match
//    runs under the stateless reader's lock that a discovery match takes.
// 2. Key derivation per message. AESGCMGMAC_Transform::compute_sessionkey (HMAC-SHA256 of
//    the master key, salt and session id) runs on every decoded message, and OpenSSL 3's
//    EVP_PKEY_new_mac_key makes each call cost about 7-11 us here; a sender changes its
//    session id only every 32 messages. The function is pure, so its results are kept per
//    thread and a repeated input gets the identical key without the HMAC.
#include <uvms/runtime/security.hpp>

#include <dlfcn.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>  // explicit_bzero (glibc)
#include <mutex>

namespace {

// Mangled names in libfastrtps.so.2.9 (nm -D); the signatures below match them
// (a member function's `this` comes first).
#define UVMS_SYM_MATCH "_ZN8eprosima8fastrtps4rtps8security15SecurityManager23match_builtin_endpointsERKNS1_20ParticipantProxyDataE"
#define UVMS_SYM_MATCH_KX \
  "_ZN8eprosima8fastrtps4rtps8security15SecurityManager36match_builtin_key_exchange_endpointsERKNS1_20ParticipantProxyDataE"
#define UVMS_SYM_SESSION_KEY \
  "_ZN8eprosima8fastrtps4rtps8security20AESGCMGMAC_Transform18compute_sessionkeyERSt5arrayIhLm32EEbRKS5_S8_ji"

using MatchFn = void (*)(void* self, const void* participant_data);
using SessionKeyFn = void (*)(void* self, std::array<std::uint8_t, 32>& session_key,
                              bool receiver_specific, const std::array<std::uint8_t, 32>& master_key,
                              const std::array<std::uint8_t, 32>& master_salt,
                              std::uint32_t session_id, int key_len);

template <class Fn>
Fn original(const char* symbol) {
  void* f = dlsym(RTLD_NEXT, symbol);
  if (f == nullptr) {
    // Only Fast DDS calls these, so it defines them: this cannot happen with a matching
    // library; stop rather than skip the security code.
    std::fprintf(stderr, "security: Fast DDS symbol %s not found (%s)\n", symbol, dlerror());
    std::abort();
  }
  return reinterpret_cast<Fn>(f);
}

std::atomic<std::uint64_t> g_discovery_matches{0};
std::atomic<std::uint64_t> g_key_exchange_matches{0};
std::atomic<std::uint64_t> g_derived{0};
std::atomic<std::uint64_t> g_reused{0};

constexpr char kSymMatch[] = UVMS_SYM_MATCH;
constexpr char kSymMatchKx[] = UVMS_SYM_MATCH_KX;

// One mutex per function (per instantiation): see the file comment.
template <const char* Symbol>
void serialisedMatch(void* self, const void* participant_data, std::atomic<std::uint64_t>& count) {
  static const MatchFn match = original<MatchFn>(Symbol);
  static std::mutex m;
  std::lock_guard<std::mutex> lock(m);
  count.fetch_add(1, std::memory_order_relaxed);
  match(self, participant_data);
}

// Per thread, so no lock on the receive path. 64 entries, replaced in turn: one per remote
// key in use by this thread (the recorder's receive thread decodes about 30 writers); a miss
// costs only the HMAC it would have cost anyway. Wiped when the thread ends.
struct SessionKeyCache {
  struct Entry {
    bool used = false;
    bool receiver_specific = false;
    int key_len = 0;
    std::uint32_t session_id = 0;
    std::array<std::uint8_t, 32> master_key{};
    std::array<std::uint8_t, 32> master_salt{};
    std::array<std::uint8_t, 32> session_key{};
  };
  std::array<Entry, 64> entries{};
  std::size_t next = 0;
  ~SessionKeyCache() { explicit_bzero(entries.data(), sizeof(entries)); }
};

}  // namespace

extern "C" {
// Definitions under Fast DDS's mangled names (asm labels): see the file comment.
void uvmsMatchBuiltinEndpoints(void* self, const void* participant_data) __asm__(UVMS_SYM_MATCH);
void uvmsMatchBuiltinKeyExchangeEndpoints(void* self, const void* participant_data)
    __asm__(UVMS_SYM_MATCH_KX);
void uvmsComputeSessionKey(void* self, std::array<std::uint8_t, 32>& session_key,
                           bool receiver_specific, const std::array<std::uint8_t, 32>& master_key,
                           const std::array<std::uint8_t, 32>& master_salt,
                           std::uint32_t session_id, int key_len) __asm__(UVMS_SYM_SESSION_KEY);

__attribute__((visibility("default"))) void uvmsMatchBuiltinEndpoints(void* self,
                                                                       const void* participant_data) {
  serialisedMatch<kSymMatch>(self, participant_data, g_discovery_matches);
}

__attribute__((visibility("default"))) void uvmsMatchBuiltinKeyExchangeEndpoints(
    void* self, const void* participant_data) {
  serialisedMatch<kSymMatchKx>(self, participant_data, g_key_exchange_matches);
}

__attribute__((visibility("default"))) void uvmsComputeSessionKey(
    void* self, std::array<std::uint8_t, 32>& session_key, bool receiver_specific,
    const std::array<std::uint8_t, 32>& master_key, const std::array<std::uint8_t, 32>& master_salt,
    std::uint32_t session_id, int key_len) {
  static const SessionKeyFn derive = original<SessionKeyFn>(UVMS_SYM_SESSION_KEY);
  thread_local SessionKeyCache cache;
  for (const auto& e : cache.entries) {
    // Every input of the derivation (all 32 bytes of key and salt, not only key_len).
    if (e.used && e.session_id == session_id && e.key_len == key_len &&
        e.receiver_specific == receiver_specific && e.master_key == master_key &&
        e.master_salt == master_salt) {
      session_key = e.session_key;
      g_reused.fetch_add(1, std::memory_order_relaxed);
      return;
    }
  }
  derive(self, session_key, receiver_specific, master_key, master_salt, session_id, key_len);
  g_derived.fetch_add(1, std::memory_order_relaxed);
  auto& e = cache.entries[cache.next];
  cache.next = (cache.next + 1) % cache.entries.size();
  e.used = true;
  e.receiver_specific = receiver_specific;
  e.key_len = key_len;
  e.session_id = session_id;
  e.master_key = master_key;
  e.master_salt = master_salt;
  e.session_key = session_key;
}
}  // extern "C"

namespace uvms::runtime {

SecurityFixes securityFixes() {
  SecurityFixes f;
  // Active when the process-wide lookup (the one that binds Fast DDS's calls) finds our
  // definitions, i.e. the executable exports them.
  f.active = dlsym(RTLD_DEFAULT, UVMS_SYM_MATCH) == reinterpret_cast<void*>(&uvmsMatchBuiltinEndpoints) &&
             dlsym(RTLD_DEFAULT, UVMS_SYM_MATCH_KX) ==
                 reinterpret_cast<void*>(&uvmsMatchBuiltinKeyExchangeEndpoints) &&
             dlsym(RTLD_DEFAULT, UVMS_SYM_SESSION_KEY) == reinterpret_cast<void*>(&uvmsComputeSessionKey);
  f.discovery_matches = g_discovery_matches.load(std::memory_order_relaxed);
  f.key_exchange_matches = g_key_exchange_matches.load(std::memory_order_relaxed);
  f.session_keys_derived = g_derived.load(std::memory_order_relaxed);
  f.session_keys_reused = g_reused.load(std::memory_order_relaxed);
  return f;
}

}  // namespace uvms::runtime
