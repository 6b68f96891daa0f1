#include <uvms/runtime/scheduling.hpp>

#include <dirent.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <stdexcept>

namespace uvms::runtime {

namespace {

constexpr int kMaxCpu = 1023;  // CPU_SETSIZE - 1 with glibc's default cpu_set_t

int parseCpu(const std::string& part, const std::string& whole) {
  if (part.empty() || part.size() > 4 || part.find_first_not_of("0123456789") != std::string::npos)
    throw std::invalid_argument("--cpu-affinity: '" + whole +
                                "' is not a CPU list (e.g. 0, 0,1, 0-3,6; CPUs 0.." +
                                std::to_string(kMaxCpu) + ")");
  const long v = std::strtol(part.c_str(), nullptr, 10);
  if (v > kMaxCpu)
    throw std::invalid_argument("--cpu-affinity: CPU " + part + " is out of range (0.." +
                                std::to_string(kMaxCpu) + ")");
  return static_cast<int>(v);
}

std::string joinCpus(const std::vector<int>& cpus) {
  std::ostringstream os;
  for (std::size_t i = 0; i < cpus.size(); ++i) os << (i ? "," : "") << cpus[i];
  return os.str();
}

// Every thread of this process, including the main one.
std::vector<pid_t> threads() {
  std::vector<pid_t> tids;
  if (DIR* d = opendir("/proc/self/task")) {
    while (dirent* e = readdir(d))
      if (e->d_name[0] != '.') tids.push_back(static_cast<pid_t>(std::atoi(e->d_name)));
    closedir(d);
  }
  if (tids.empty()) tids.push_back(static_cast<pid_t>(syscall(SYS_gettid)));
  return tids;
}

std::string rtprioLimit() {
  rlimit lim{};
  getrlimit(RLIMIT_RTPRIO, &lim);
  return lim.rlim_cur == RLIM_INFINITY ? std::string("unlimited")
                                       : std::to_string(static_cast<long long>(lim.rlim_cur));
}

}  // namespace

std::vector<int> parseCpuList(const std::string& text) {
  std::vector<int> cpus;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto dash = item.find('-');
    if (dash == std::string::npos) {
      cpus.push_back(parseCpu(item, text));
      continue;
    }
    const int a = parseCpu(item.substr(0, dash), text);
    const int b = parseCpu(item.substr(dash + 1), text);
    if (a > b) throw std::invalid_argument("--cpu-affinity: range '" + item + "' must be low-high");
    for (int c = a; c <= b; ++c) cpus.push_back(c);
  }
  if (cpus.empty() || (!text.empty() && text.back() == ','))
    throw std::invalid_argument("--cpu-affinity: '" + text + "' is not a CPU list (e.g. 0, 0,1, 0-3,6)");
  std::sort(cpus.begin(), cpus.end());
  cpus.erase(std::unique(cpus.begin(), cpus.end()), cpus.end());
  return cpus;
}

SchedulingResult applyScheduling(const SchedulingOptions& o, Path path) {
  SchedulingResult r;
  std::string sched = "default scheduler";
  std::string cpus = "all cpus";
  const std::vector<pid_t> tids = threads();
  if (!o.cpu_affinity.empty()) {
    const std::vector<int> list = parseCpuList(o.cpu_affinity);
    cpu_set_t set;
    CPU_ZERO(&set);
    for (int c : list) CPU_SET(c, &set);
    int err = 0;
    for (pid_t t : tids)
      if (sched_setaffinity(t, sizeof(set), &set) != 0 && err == 0) err = errno;
    if (err == 0)
      cpus = "cpus " + joinCpus(list);
    else
      r.warnings.push_back("--cpu-affinity " + o.cpu_affinity + " not applied: " + std::strerror(err) +
                           (err == EINVAL ? " (none of those CPUs is available to this process)" : "") +
                           "; running on every CPU allowed");
  }
  const int priority = o.rt_priority <= 0 ? 0
                       : path == Path::kCritical ? o.rt_priority
                                                 : std::max(1, o.rt_priority - 10);
  if (priority > 0) {
    sched_param p{};
    p.sched_priority = priority;
    int err = 0;
    for (pid_t t : tids)
      if (sched_setscheduler(t, SCHED_FIFO, &p) != 0 && err == 0) err = errno;
    if (err == 0)
      sched = "SCHED_FIFO " + std::to_string(priority);
    else
      r.warnings.push_back("--rt-priority " + std::to_string(o.rt_priority) + " not applied: " +
                           std::strerror(err) +
                           (err == EPERM ? " (needs CAP_SYS_NICE or RLIMIT_RTPRIO >= the priority; "
                                           "rtprio limit is " + rtprioLimit() + ")"
                                         : "") +
                           "; running with the default scheduler");
  } else if (path == Path::kOffPath && o.offpath_nice > 0) {
    int err = 0;
    for (pid_t t : tids)
      if (setpriority(PRIO_PROCESS, static_cast<id_t>(t), o.offpath_nice) != 0 && err == 0) err = errno;
    if (err == 0)
      sched += ", nice " + std::to_string(o.offpath_nice);
    else
      r.warnings.push_back("--offpath-nice " + std::to_string(o.offpath_nice) + " not applied: " +
                           std::strerror(err));
  }
  r.summary = sched + ", " + cpus;
  return r;
}

}  // namespace uvms::runtime
