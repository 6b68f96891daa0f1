#include "uvms/shm/in_use.hpp"

#include <dirent.h>
#include <unistd.h>

#include <cstring>
#include <fstream>

namespace uvms::shm {

std::set<std::string> names_in_use() {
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

}  // namespace uvms::shm
