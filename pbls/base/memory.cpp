#include "pbls/base/memory.h"

#include "pbls/base/error.h"

#include <sys/resource.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

namespace pbls {

namespace {

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kAddressSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kAddressSanitizer = true;
#else
constexpr bool kAddressSanitizer = false;
#endif
#else
constexpr bool kAddressSanitizer = false;
#endif

void lower(MemoryLimit& m, uint64_t bytes, const std::string& source) {
  if (bytes < m.bytes) {
    m.bytes = bytes;
    m.source = source;
  }
}

// "12G", "640M", "1024" -> bytes; 0 when unreadable.
uint64_t parse_size(const std::string& s) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || !(v >= 0.0)) return 0;
  double scale = 1.0;
  switch (*end) {
    case 'K': case 'k': scale = 1024.0; ++end; break;
    case 'M': case 'm': scale = 1024.0 * 1024.0; ++end; break;
    case 'G': case 'g': scale = 1024.0 * 1024.0 * 1024.0; ++end; break;
    default: break;
  }
  if (*end != '\0') return 0;
  return uint64_t(std::min(v * scale, 1.8e19));
}

// A number in a cgroup file, or nothing ("max", missing file).
bool read_number(const char* path, uint64_t& out) {
  std::ifstream f(path);
  std::string s;
  if (!(f >> s) || s == "max") return false;
  char* end = nullptr;
  out = std::strtoull(s.c_str(), &end, 10);
  return end != s.c_str();
}

}  // namespace

MemoryLimit available_memory() {
  MemoryLimit m;
  {
    std::ifstream f("/proc/meminfo");
    std::string key, unit;
    uint64_t kib = 0;
    while (f >> key >> kib) {
      std::getline(f, unit);
      if (key == "MemAvailable:") lower(m, kib * 1024, "MemAvailable in /proc/meminfo");
    }
  }
  uint64_t max = 0, current = 0;
  if (read_number("/sys/fs/cgroup/memory.max", max) && read_number("/sys/fs/cgroup/memory.current", current))
    lower(m, max > current ? max - current : 0, "the cgroup's memory.max less memory.current");
  rlimit r{};
  if (!kAddressSanitizer && getrlimit(RLIMIT_AS, &r) == 0 && r.rlim_cur != RLIM_INFINITY)
    lower(m, uint64_t(r.rlim_cur), "RLIMIT_AS (ulimit -v)");
  if (getrlimit(RLIMIT_DATA, &r) == 0 && r.rlim_cur != RLIM_INFINITY)
    lower(m, uint64_t(r.rlim_cur), "RLIMIT_DATA (ulimit -d)");
  if (const char* e = std::getenv("PBLS_MEMORY_LIMIT"); e && *e) {
    if (const uint64_t b = parse_size(e)) lower(m, b, "$PBLS_MEMORY_LIMIT");
  }
  return m;
}

std::string bytes_text(uint64_t bytes) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB"};
  double v = double(bytes);
  int u = 0;
  while (v >= 1024.0 && u < 5) {
    v /= 1024.0;
    ++u;
  }
  char b[32];
  if (u == 0) std::snprintf(b, sizeof b, "%llu B", static_cast<unsigned long long>(bytes));
  else std::snprintf(b, sizeof b, v < 10.0 ? "%.1f %s" : "%.0f %s", v, units[u]);
  return b;
}

void check_memory(const std::string& what, uint64_t bytes, const std::string& detail) {
  const MemoryLimit m = available_memory();
  if (bytes <= m.bytes) return;
  throw Error(what + " needs an estimated " + bytes_text(bytes) + " (" + detail + "), more than the " +
              bytes_text(m.bytes) + " available (" + m.source + ")");
}

}  // namespace pbls
