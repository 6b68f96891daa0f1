#pragma once
// The calling thread's log tag (" v<id>" in a process serving several vehicles, else
// empty), shared by setup_logging's pattern flag and tag_log_vehicle.
#include <string>

namespace uvms::dds::detail {
std::string& log_vehicle_tag();
}  // namespace uvms::dds::detail
