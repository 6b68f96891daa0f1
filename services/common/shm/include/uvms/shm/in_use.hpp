#pragma once
/// @file Which /dev/shm files live processes still use (no DDS: the launcher needs it too).
#include <set>
#include <string>

namespace uvms::shm {

/// Names (relative to /dev/shm) of the files some process visible in /proc maps or holds
/// open. A process in another PID namespace that shares /dev/shm is not visible: callers
/// must treat "not in use" as "no visible user", not as proof.
std::set<std::string> names_in_use();

}  // namespace uvms::shm
