#include "reference_step.hpp"

#include <uvms/conversions/conversions.hpp>

namespace uvms::reference {

void ReferenceStep::step(std::uint32_t vehicle_id, std::uint64_t k, ::uvms::Reference& out) {
  const double t = static_cast<double>(k) * scenario_.dt;
  scenario_.reference.evaluate(t, r_);
  conversions::toIdl(r_, conversions::Stamp{vehicle_id, k, t}, out);
}

}  // namespace uvms::reference
