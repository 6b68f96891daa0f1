// The control step allocates nothing: global operator new is counted around Controller::step.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <uvms/control/rmpf.hpp>

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  ++g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return ::operator new(size); }
void* operator new(std::size_t size, std::align_val_t align) {
  ++g_allocations;
  const std::size_t a = static_cast<std::size_t>(align);
  if (void* p = std::aligned_alloc(a, (size + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t align) {
  return ::operator new(size, align);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace {

TEST(Allocation, ControlStepAndSelfFactorisingCompensatorAllocateNothing) {
  uvms::rmpf::CompensationConfig config;
  config.estimator.gain = uvms::plant::Vec4::Constant(640.0);  // about 20 rad/s
  uvms::rmpf::Controller controller(config);
  uvms::rmpf::Compensator compensator(config);
  uvms::plant::State x;
  x.q << 0.3, -1.2, 0.4, 1.1;
  x.qd << 0.2, -0.1, 0.3, -0.5;
  uvms::control::Reference r;
  r.q << 0.4, -1.0, 0.5, 0.9;
  uvms::rmpf::ControlOutput out;
  uvms::rmpf::Compensation c;
  const long before = g_allocations.load();
  for (int k = 0; k < 100; ++k) {
    controller.step(x, r, uvms::control::Actuation{}, 0.5, 1e-3, out);
    compensator.step(x, r, uvms::control::Actuation{}, 0.5, 1e-3, c);
  }
  const long after = g_allocations.load();
  EXPECT_EQ(after - before, 0);
  // The counter works: an allocation in the window is seen.
  void* probe = ::operator new(sizeof(double));
  EXPECT_EQ(g_allocations.load(), after + 1);
  ::operator delete(probe);
  EXPECT_TRUE(out.tau.allFinite());
}

}  // namespace
