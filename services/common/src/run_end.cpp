#include <uvms/dds/run_end.hpp>

#include <spdlog/spdlog.h>

namespace uvms::dds {

void log_plant_gone(std::uint64_t last_step, const PlantGoneWatch& watch) {
  spdlog::warn("did step {}, the last one, but the plant left without its final state "
               "(no PlantState writer for {:.1f} s): ending the run",
               last_step, std::chrono::duration<double>(watch.grace()).count());
}

}  // namespace uvms::dds
