// Deliberately faulty program: the sanitizer leg's check on itself
// (tests/sanitizers/CMakeLists.txt). Each mode commits one error that the
// debug-asan preset must report and stop at; a run that gets past the
// error prints "not halted" and the check fails. Nothing else links it.
#include <climits>
#include <cstdio>
#include <cstring>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: sanitizer_canary heap-overflow|signed-overflow|leak\n");
    return 2;
  }
  const char* mode = argv[1];
  if (std::strcmp(mode, "heap-overflow") == 0) {
    std::vector<int> v(4, 1);
    volatile int* p = v.data();
    // argc is 2 here, so the index is 4: one past the end of the vector's
    // heap block (the index comes from argc so the compiler cannot see it).
    const int x = p[argc + 2];
    std::printf("not halted: read %d\n", x);
    return 0;
  }
  if (std::strcmp(mode, "signed-overflow") == 0) {
    volatile int big = INT_MAX;
    const int y = big + (argc - 1);  // INT_MAX + 1: undefined behaviour
    std::printf("not halted: %d\n", y);
    return 0;
  }
  if (std::strcmp(mode, "leak") == 0) {
    volatile int* q = new int[16];
    q[0] = argc;
    q = nullptr;  // the only pointer is gone: LeakSanitizer reports at exit
    std::printf("leaked\n");
    return 0;
  }
  std::fprintf(stderr, "sanitizer_canary: unknown mode '%s'\n", mode);
  return 2;
}
