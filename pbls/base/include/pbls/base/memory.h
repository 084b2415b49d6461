/// @file memory.h
/// @brief Refusing an allocation that cannot succeed before it is tried.
///
/// A film of 65536x65536 pixels or a point budget of two billion points is
/// valid input to the readers but cannot be held in memory; allocating it
/// anyway ends in std::bad_alloc (or the OOM killer) long after the scene
/// was read, with nothing said about which key asked for it. Callers that
/// know the size of a large allocation in advance compare their estimate
/// with available_memory() and refuse with a message naming the key and
/// both sizes.
#pragma once

#include <cstdint>
#include <string>

namespace pbls {

struct MemoryLimit {
  uint64_t bytes = UINT64_MAX;  ///< UINT64_MAX: no limit could be found
  std::string source;           ///< where the figure comes from, for messages
};

/// The smallest of: MemAvailable in /proc/meminfo (memory the kernel can
/// give without swapping), the cgroup v2 limit less its current use
/// (/sys/fs/cgroup/memory.max, memory.current), and the soft RLIMIT_AS and
/// RLIMIT_DATA (`ulimit -v`, `ulimit -d`). $PBLS_MEMORY_LIMIT (bytes, or
/// with a K, M or G suffix) caps it further, for tests and for shared
/// machines. A run under AddressSanitizer ignores RLIMIT_AS (its shadow
/// memory reserves terabytes of address space) and counts the rest.
MemoryLimit available_memory();

/// "1.5 GiB", "640 MiB", "12 KiB", "100 B".
std::string bytes_text(uint64_t bytes);

/// Throws pbls::Error "<what> needs an estimated <size> (<detail>), more
/// than the <size> available (<source>)" when `bytes` exceeds the
/// available memory.
void check_memory(const std::string& what, uint64_t bytes, const std::string& detail);

}  // namespace pbls
