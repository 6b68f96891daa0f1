// The Fast DDS 2.9.1 workarounds of uvms::runtime (services/runtime/src/fastdds_security_fixes.cpp):
// an executable linking uvms::runtime is where the process-wide lookup finds the three
// functions (so Fast DDS's own calls reach them), and the session-key cache returns exactly
// what the library derives, which is the HMAC-SHA256 of DDS Security 1.1, 9.5.3.3.1.
#include <dlfcn.h>

#include <array>
#include <cstdint>
#include <cstring>
#include <random>

#include <gtest/gtest.h>
#include <openssl/evp.h>
#include <openssl/hmac.h>

#include <uvms/runtime/security.hpp>

namespace {

using Key = std::array<std::uint8_t, 32>;
using SessionKeyFn = void (*)(void*, Key&, bool, const Key&, const Key&, std::uint32_t, int);
constexpr const char* kSessionKeySymbol =
    "_ZN8eprosima8fastrtps4rtps8security20AESGCMGMAC_Transform18compute_sessionkeyERSt5arrayIhLm32EEbRKS5_S8_ji";

// What Fast DDS calls (the process-wide binding) and the library's own definition.
SessionKeyFn bound() { return reinterpret_cast<SessionKeyFn>(dlsym(RTLD_DEFAULT, kSessionKeySymbol)); }
SessionKeyFn library() { return reinterpret_cast<SessionKeyFn>(dlsym(RTLD_NEXT, kSessionKeySymbol)); }

// HMAC-SHA256(master_key, "SessionKey" | master_salt | session_id), key and salt cut to
// key_len bytes; "SessionReceiverKey" for receiver-specific keys.
Key reference(bool receiver_specific, const Key& master_key, const Key& salt, std::uint32_t session_id,
              int key_len) {
  const char* label = receiver_specific ? "SessionReceiverKey" : "SessionKey";
  std::uint8_t source[18 + 32 + 4];
  std::size_t n = std::strlen(label);
  std::memcpy(source, label, n);
  std::memcpy(source + n, salt.data(), static_cast<std::size_t>(key_len));
  n += static_cast<std::size_t>(key_len);
  std::memcpy(source + n, &session_id, 4);
  n += 4;
  Key out{};
  unsigned int len = 0;
  HMAC(EVP_sha256(), master_key.data(), key_len, source, n, out.data(), &len);
  return out;
}

Key randomKey(std::mt19937& rng) {
  Key k{};
  for (auto& b : k) b = static_cast<std::uint8_t>(rng());
  return k;
}

TEST(SecurityFixes, ActiveInAnExecutableLinkingUvmsDds) {
  ASSERT_NE(library(), nullptr) << "libfastrtps defines no compute_sessionkey";
  EXPECT_TRUE(uvms::runtime::securityFixes().active);
  EXPECT_NE(bound(), library()) << "Fast DDS's calls would bypass the cache";
}

TEST(SecurityFixes, SessionKeyCacheReturnsTheLibraryDerivation) {
  std::mt19937 rng(17);
  const SessionKeyFn cached = bound();
  const SessionKeyFn original = library();
  for (int i = 0; i < 200; ++i) {
    const bool receiver = (i % 3) == 0;
    const int len = (i % 2) == 0 ? 32 : 16;
    const Key master = randomKey(rng);
    const Key salt = randomKey(rng);
    const auto session = static_cast<std::uint32_t>(rng());
    const auto before = uvms::runtime::securityFixes();
    Key a{}, b{}, c{};
    cached(nullptr, a, receiver, master, salt, session, len);  // derived
    cached(nullptr, b, receiver, master, salt, session, len);  // reused
    original(nullptr, c, receiver, master, salt, session, len);
    const auto after = uvms::runtime::securityFixes();
    ASSERT_EQ(a, c) << "case " << i;
    ASSERT_EQ(b, c) << "case " << i;
    ASSERT_EQ(c, reference(receiver, master, salt, session, len)) << "case " << i;
    EXPECT_EQ(after.session_keys_derived - before.session_keys_derived, 1u);
    EXPECT_EQ(after.session_keys_reused - before.session_keys_reused, 1u);
  }
}

TEST(SecurityFixes, AnyChangedInputIsDerivedAgain) {
  std::mt19937 rng(5);
  const SessionKeyFn cached = bound();
  const Key master = randomKey(rng);
  const Key salt = randomKey(rng);
  Key base{}, k{};
  cached(nullptr, base, false, master, salt, 7, 32);
  auto derivedAfter = [&](auto&& call) {
    const auto before = uvms::runtime::securityFixes().session_keys_derived;
    call();
    return uvms::runtime::securityFixes().session_keys_derived - before;
  };
  Key m2 = master;
  m2[31] ^= 1;
  Key s2 = salt;
  s2[0] ^= 0x80;
  EXPECT_EQ(derivedAfter([&] { cached(nullptr, k, false, master, salt, 8, 32); }), 1u);
  EXPECT_NE(k, base);
  EXPECT_EQ(derivedAfter([&] { cached(nullptr, k, true, master, salt, 7, 32); }), 1u);
  EXPECT_NE(k, base);
  EXPECT_EQ(derivedAfter([&] { cached(nullptr, k, false, m2, salt, 7, 32); }), 1u);
  EXPECT_NE(k, base);
  EXPECT_EQ(derivedAfter([&] { cached(nullptr, k, false, master, s2, 7, 32); }), 1u);
  EXPECT_NE(k, base);
  EXPECT_EQ(derivedAfter([&] { cached(nullptr, k, false, master, salt, 7, 16); }), 1u);
  EXPECT_EQ(derivedAfter([&] { cached(nullptr, k, false, master, salt, 7, 32); }), 0u);
  EXPECT_EQ(k, base);
}

}  // namespace
