#include <uvms/runtime/current_run.hpp>

#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <uvms/runtime/parse.hpp>

namespace uvms::runtime {

namespace {

std::string folder() {
  if (const char* d = std::getenv(kStateDirEnv); d != nullptr && *d != '\0') return d;
  if (const char* x = std::getenv("XDG_RUNTIME_DIR"); x != nullptr && *x != '\0')
    return std::string(x) + "/uvms-rmpf";
  return "/tmp/uvms-rmpf-" + std::to_string(::getuid());
}

std::optional<CurrentRun> parseFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) return std::nullopt;
  CurrentRun r;
  bool domain = false, pid = false;
  std::string line;
  try {
    while (std::getline(in, line)) {
      const auto eq = line.find('=');
      if (eq == std::string::npos) continue;
      const std::string key = line.substr(0, eq), value = line.substr(eq + 1);
      if (key == "domain") r.domain = static_cast<std::uint32_t>(parseUnsigned(key, value, 0, kMaxDomain)), domain = true;
      if (key == "pid") r.pid = static_cast<long>(parseUnsigned(key, value, 1, 0x7fffffff)), pid = true;
      if (key == "out") r.out = value;
    }
  } catch (const UsageError&) {
    return std::nullopt;
  }
  if (!domain || !pid) return std::nullopt;
  return r;
}

}  // namespace

std::string currentRunFile() { return folder() + "/current-run"; }

bool writeCurrentRun(std::uint32_t domain, const std::string& out) {
  const std::string dir = folder();
  if (::mkdir(dir.c_str(), 0700) != 0 && errno != EEXIST) return false;
  const std::string path = currentRunFile();
  const std::string tmp = path + "." + std::to_string(::getpid()) + ".tmp";
  {
    std::ofstream f(tmp, std::ios::trunc);
    f << "domain=" << domain << "\npid=" << ::getpid() << "\nout=" << out << "\n";
    if (!f.flush()) {
      std::remove(tmp.c_str());
      return false;
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    return false;
  }
  return true;
}

void removeCurrentRun() {
  const std::string path = currentRunFile();
  const auto r = parseFile(path);
  if (r && r->pid == static_cast<long>(::getpid())) std::remove(path.c_str());
}

std::optional<CurrentRun> readCurrentRun() {
  auto r = parseFile(currentRunFile());
  // A launcher killed before it could remove the file left it behind: ignored.
  if (!r || (::kill(static_cast<pid_t>(r->pid), 0) != 0 && errno == ESRCH)) return std::nullopt;
  return r;
}

}  // namespace uvms::runtime
