#include <uvms/runtime/shm.hpp>

#include <dirent.h>
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <map>

namespace uvms::shm {

namespace {

bool startsWith(const std::string& s, const char* prefix) { return s.rfind(prefix, 0) == 0; }
bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// True when some process holds a flock on path (we could not take one at once).
bool locked(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool held = ::flock(fd, LOCK_EX | LOCK_NB) != 0;
  ::close(fd);  // releases the probe's own lock
  return held;
}

// The segment or port a file belongs to: "fastrtps_port7411" for "fastrtps_port7411_el",
// "sem.fastrtps_port7411_mutex"; the file itself otherwise.
std::string baseOf(const std::string& name) {
  std::string b = name;
  if (startsWith(b, "sem.")) b = b.substr(4);
  for (const char* s : {"_el", "_sl", "_mutex"})
    if (endsWith(b, s)) b.resize(b.size() - std::strlen(s));
  return b;
}

}  // namespace

std::set<std::string> namesInUse() {
  std::set<std::string> used;
  DIR* proc = opendir("/proc");
  if (proc == nullptr) return used;
  while (dirent* e = readdir(proc)) {
    if (e->d_name[0] < '0' || e->d_name[0] > '9') continue;
    const std::string base = std::string("/proc/") + e->d_name;
    std::ifstream maps(base + "/maps");
    std::string line;
    while (std::getline(maps, line)) {
      const auto pos = line.find("/dev/shm/");
      if (pos == std::string::npos) continue;
      std::string name = line.substr(pos + 9);
      if (const auto del = name.find(" (deleted)"); del != std::string::npos) name.erase(del);
      used.insert(name);
    }
    if (DIR* fds = opendir((base + "/fd").c_str())) {
      while (dirent* f = readdir(fds)) {
        char target[512];
        const std::string link = base + "/fd/" + f->d_name;
        const ssize_t n = readlink(link.c_str(), target, sizeof(target) - 1);
        if (n <= 0) continue;
        target[n] = '\0';
        if (std::strncmp(target, "/dev/shm/", 9) == 0) used.insert(target + 9);
      }
      closedir(fds);
    }
  }
  closedir(proc);
  return used;
}

std::vector<std::string> runFiles(const std::string& dir) {
  std::vector<std::string> out;
  if (DIR* d = opendir(dir.c_str())) {
    while (dirent* e = readdir(d)) {
      const std::string n = e->d_name;
      if (startsWith(n, "fastrtps_") || startsWith(n, "sem.fastrtps_") || startsWith(n, "uvms_participant_"))
        out.push_back(n);
    }
    closedir(d);
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::string> ofDomain(const std::vector<std::string>& names, std::uint32_t domain) {
  const unsigned lo = 7400 + 250 * domain, hi = lo + 249;
  const std::string claims = "uvms_participant_" + std::to_string(domain) + "_";
  std::vector<std::string> out;
  for (const auto& n : names) {
    if (startsWith(n, "uvms_participant_")) {
      if (startsWith(n, claims.c_str())) out.push_back(n);
      continue;
    }
    const std::string b = baseOf(n);
    if (!startsWith(b, "fastrtps_port")) {
      out.push_back(n);  // a segment: not tied to a domain by its name
      continue;
    }
    // The port number leads the rest of the name.
    const std::string rest = b.substr(std::strlen("fastrtps_port"));
    const std::size_t digits = std::min(rest.find_first_not_of("0123456789"), rest.size());
    if (digits == 0 || digits > 5) continue;
    const unsigned port = static_cast<unsigned>(std::stoul(rest.substr(0, digits)));
    if (port >= lo && port <= hi) out.push_back(n);
  }
  return out;
}

std::set<std::string> segmentsMappedBy(int pid) {
  std::set<std::string> out;
  std::ifstream maps("/proc/" + std::to_string(pid) + "/maps");
  std::string line;
  const std::string prefix = "/dev/shm/";
  while (std::getline(maps, line)) {
    const std::size_t at = line.find(prefix + "fastrtps_");
    if (at == std::string::npos) continue;
    std::string name = line.substr(at + prefix.size());
    if (const std::size_t sp = name.find(' '); sp != std::string::npos) name.resize(sp);  // " (deleted)"
    const std::string b = baseOf(name);
    if (!startsWith(b, "fastrtps_port")) out.insert(b);
  }
  return out;
}

std::vector<std::string> attributable(const std::vector<std::string>& names, const std::set<std::string>& ours) {
  std::vector<std::string> out;
  for (const auto& n : names) {
    const std::string b = baseOf(n);
    const bool segment = !startsWith(n, "uvms_participant_") && !startsWith(b, "fastrtps_port");
    if (!segment || ours.count(b) > 0) out.push_back(n);
  }
  return out;
}

std::vector<std::string> leftByDeadProcesses(const std::vector<std::string>& names, const std::string& dir) {
  // Group by segment/port: the group is alive while any of its lock files is held.
  std::map<std::string, std::vector<std::string>> groups;
  for (const auto& n : names) groups[startsWith(n, "uvms_participant_") ? n : baseOf(n)].push_back(n);
  std::set<std::string> in_use;
  bool in_use_read = false;
  std::vector<std::string> dead;
  for (const auto& [base, files] : groups) {
    bool has_lock = false, alive = false;
    for (const auto& f : files) {
      const bool lock_file = startsWith(f, "uvms_participant_") || endsWith(f, "_el") || endsWith(f, "_sl");
      if (!lock_file) continue;
      has_lock = true;
      if (locked(dir + "/" + f)) alive = true;
    }
    if (!has_lock) {
      // A port or segment without its lock file (its listener closed): dead when no
      // visible process maps or holds any of its files.
      if (!in_use_read) {
        in_use = namesInUse();
        in_use_read = true;
      }
      for (const auto& f : files) alive = alive || in_use.count(f) > 0;
      if (!alive && startsWith(base, "fastrtps_port")) {
        // Fast DDS keeps a listener-less port for its writers while a peer lives: only a
        // port whose mutex and segment nobody maps is gone.
        alive = in_use.count(base) > 0 || in_use.count("sem." + base + "_mutex") > 0;
      }
    }
    if (!alive) dead.insert(dead.end(), files.begin(), files.end());
  }
  std::sort(dead.begin(), dead.end());
  return dead;
}

std::vector<std::string> removeLeftovers(std::uint32_t domain, const std::string& dir) {
  const std::vector<std::string> dead = leftByDeadProcesses(ofDomain(runFiles(dir), domain), dir);
  std::vector<std::string> removed;
  for (const auto& f : dead) {
    const std::string path = dir + "/" + f;
    if (startsWith(f, "uvms_participant_")) {
      // Unlinked while we hold its lock, so a process claiming it at this moment sees a
      // stale inode and claims the file the path names afresh (participant_slot.cpp).
      const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
      if (fd < 0) continue;
      if (::flock(fd, LOCK_EX | LOCK_NB) == 0 && ::unlink(path.c_str()) == 0) removed.push_back(f);
      ::close(fd);
      continue;
    }
    if (::unlink(path.c_str()) == 0) removed.push_back(f);
  }
  return removed;
}

}  // namespace uvms::shm
