// Frame claims (pbls/base/claim.h): exclusive, stale claims of dead
// processes and of silent hosts taken over, heartbeats keep a live claim
// fresh, and a takeover raced by many processes has exactly one winner.
// Processes, not threads, race: the claims identify their holder by pid.
#include "pbls/base/claim.h"

#include <doctest/doctest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

namespace fs = std::filesystem;
using pbls::Claim;
using pbls::ClaimDirectory;
using pbls::ClaimState;

namespace {

struct TempDir {
  fs::path path;
  TempDir() {
    char t[] = "/tmp/pbls-claims-test.XXXXXX";
    path = mkdtemp(t);
  }
  ~TempDir() { fs::remove_all(path); }
};

int count_files(const fs::path& dir) {
  int n = 0;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) ++n;
  return n;
}

// A claim file as another host would leave it, its mtime `age` s ago.
void foreign_claim(const fs::path& dir, const std::string& key, int g, double age) {
  fs::create_directories(dir / key);
  const fs::path p = dir / key / std::to_string(g);
  std::ofstream(p) << "host some-other-host\npid 1\nstart 1\njob 99_1\n";
  timespec now{};
  clock_gettime(CLOCK_REALTIME, &now);
  timespec t[2] = {now, now};
  t[1].tv_sec -= time_t(age);
  utimensat(AT_FDCWD, p.c_str(), t, 0);
}

// Runs `child` in `n` processes at once; returns their exit codes.
template <class F>
std::vector<int> in_processes(int n, F child) {
  std::vector<pid_t> pids;
  for (int i = 0; i < n; ++i) {
    const pid_t p = fork();
    if (p == 0) _exit(child(i));
    pids.push_back(p);
  }
  std::vector<int> codes;
  for (const pid_t p : pids) {
    int s = 0;
    waitpid(p, &s, 0);
    codes.push_back(WIFEXITED(s) ? WEXITSTATUS(s) : 100);
  }
  return codes;
}

// Every process touches <dir>/<what>.<pid>, then waits until `n` such
// files exist: all of them are past this point.
void barrier(const fs::path& dir, const std::string& what, int n) {
  std::ofstream(dir / (what + "." + std::to_string(getpid()))) << "";
  for (;;) {
    int k = 0;
    for (const auto& e : fs::directory_iterator(dir)) k += e.path().filename().string().rfind(what + ".", 0) == 0;
    if (k >= n) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

// The race hook holds every racer until all have judged the old claim
// stale, so that they all race for the next generation.
fs::path g_barrier_dir;
std::string g_barrier_name;
int g_racers = 0;
void race_hook() { barrier(g_barrier_dir, g_barrier_name, g_racers); }

}  // namespace

TEST_CASE("claims: a claim is exclusive until released, a release is the next generation and frees the key") {
  TempDir t;
  const ClaimDirectory claims(t.path, 60.0);
  std::unique_ptr<Claim> a = claims.try_claim("shot.0001");
  REQUIRE(a);
  CHECK(a->generation() == 0);
  CHECK_FALSE(a->replaced().claimed);
  ClaimState s;
  CHECK_FALSE(claims.try_claim("shot.0001", &s));
  CHECK(s.claimed);
  CHECK_FALSE(s.stale);
  CHECK(s.holder.pid == long(getpid()));
  CHECK(s.holder.start > 0);
  // Another key is free.
  CHECK(claims.try_claim("shot.0002"));
  a->release();
  CHECK(count_files(t.path / "shot.0001") == 2);
  s = claims.state("shot.0001");
  CHECK_FALSE(s.claimed);
  CHECK(s.generation == 1);
  CHECK(s.holder.released);
  std::unique_ptr<Claim> b = claims.try_claim("shot.0001");
  REQUIRE(b);
  CHECK(b->generation() == 2);
  CHECK_FALSE(b->replaced().claimed);
  CHECK(claims.keys() == std::vector<std::string>{"shot.0001", "shot.0002"});
}

TEST_CASE("claims: the claim of a dead process on this host is taken over at once, with its history") {
  TempDir t;
  const ClaimDirectory claims(t.path, 3600.0);
  // The child claims and dies without releasing (_exit runs no destructors).
  const std::vector<int> codes = in_processes(1, [&](int) {
    auto c = claims.try_claim("f.0007");
    const bool won = bool(c);
    (void)c.release();  // leaked on purpose: the file stays, as after SIGKILL
    return won ? 0 : 1;
  });
  REQUIRE(codes[0] == 0);
  const ClaimState s = claims.state("f.0007");
  CHECK(s.claimed);
  CHECK(s.stale);  // dead, although far younger than the timeout
  CHECK(s.why_stale.find("is gone") != std::string::npos);
  std::unique_ptr<Claim> c = claims.try_claim("f.0007");
  REQUIRE(c);
  CHECK(c->generation() == 1);
  CHECK(c->replaced().claimed);
  CHECK(c->replaced().holder.pid != long(getpid()));
  // The dead process's generation stays as history, and the release after it.
  c->release();
  CHECK(count_files(t.path / "f.0007") == 3);
  CHECK_FALSE(claims.state("f.0007").claimed);
}

TEST_CASE("claims: another host's claim is stale only after the timeout without a heartbeat") {
  TempDir t;
  const ClaimDirectory claims(t.path, 30.0);
  foreign_claim(t.path, "a.0000", 0, 5.0);  // 5 s < 30 s: held
  ClaimState s;
  CHECK_FALSE(claims.try_claim("a.0000", &s));
  CHECK(s.holder.host == "some-other-host");
  CHECK(s.holder.job == "99_1");
  CHECK(s.age_seconds == doctest::Approx(5.0).epsilon(0.1));
  foreign_claim(t.path, "b.0000", 0, 45.0);  // 45 s > 30 s: stale
  std::unique_ptr<Claim> c = claims.try_claim("b.0000", &s);
  REQUIRE(c);
  CHECK(c->generation() == 1);
  CHECK(c->replaced().why_stale.find("no heartbeat") != std::string::npos);
}

TEST_CASE("claims: the heartbeat keeps a live claim younger than its timeout") {
  TempDir t;
  // 0.4 s timeout: beats every 0.1 s. Held for 1.2 s (three timeouts), the
  // claim must never look older than the timeout to another process. The
  // margin is the machine's scheduling delay of the heartbeat thread: a
  // loaded machine may delay a beat by tens of ms, not by 0.3 s.
  const ClaimDirectory claims(t.path, 0.4);
  std::unique_ptr<Claim> c = claims.try_claim("h.0000");
  REQUIRE(c);
  double oldest = 0.0;
  for (int i = 0; i < 12; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    oldest = std::max(oldest, claims.state("h.0000").age_seconds);
  }
  CHECK(oldest < 0.4);
  // Destroyed unreleased (an exception while working), a claim frees the
  // key with an "abandoned" release.
  c.reset();
  const ClaimState s = claims.state("h.0000");
  CHECK_FALSE(s.claimed);
  CHECK(s.generation == 1);
  CHECK(s.holder.released);
}

TEST_CASE("claims: many processes racing to take over one stale claim, or to claim free keys: one winner each") {
  TempDir t;
  const ClaimDirectory claims(t.path / "claims", 3600.0);
  g_barrier_dir = t.path;
  g_racers = 8;
  for (int round = 0; round < 5; ++round) {
    const std::string key = "race." + std::to_string(round);
    // A silent holder at generation `round` (its history below it).
    for (int g = 0; g <= round; ++g) foreign_claim(claims.dir(), key, g, 7200.0);  // older than the timeout
    g_barrier_name = "judged" + std::to_string(round);
    pbls::detail::set_claim_race_hook(&race_hook);
    // 0: won, 1: lost, 2: error. Everyone stays alive until all are done,
    // so that no late racer finds the winner dead.
    const std::vector<int> codes = in_processes(8, [&](int) {
      int code = 2;
      std::unique_ptr<Claim> c;
      try {
        c = claims.try_claim(key);
        code = !c ? 1 : c->generation() == round + 1 ? 0 : 2;
      } catch (...) {
      }
      barrier(t.path, "done" + std::to_string(round), 8);
      (void)c.release();  // dies holding it (no destructor), as after SIGKILL
      return code;
    });
    pbls::detail::set_claim_race_hook(nullptr);
    INFO("round " << round);
    CHECK(std::count(codes.begin(), codes.end(), 0) == 1);
    CHECK(std::count(codes.begin(), codes.end(), 1) == 7);
    // The winner's exit leaves a dead claim behind, the history intact.
    for (int g = 0; g <= round + 1; ++g) CHECK(fs::exists(claims.dir() / key / std::to_string(g)));
    CHECK(count_files(claims.dir() / key) == round + 2);
  }
  // Free keys, no hook: 6 processes claim 30 keys each; every key is won by
  // exactly one (each process writes the keys it won to its own file).
  const std::vector<int> codes = in_processes(6, [&](int i) {
    std::vector<std::unique_ptr<Claim>> held;
    {
      std::ofstream won(t.path / ("won." + std::to_string(i)));
      for (int k = 0; k < 30; ++k)
        if (auto c = claims.try_claim("free." + std::to_string(k))) {
          won << k << "\n";
          held.push_back(std::move(c));
        }
    }
    barrier(t.path, "free-done", 6);  // hold them until all have tried
    for (auto& c : held) c->release();
    return 0;
  });
  for (const int c : codes) CHECK(c == 0);
  std::vector<int> winners(30, 0);
  for (int i = 0; i < 6; ++i) {
    std::ifstream f(t.path / ("won." + std::to_string(i)));
    for (int k; f >> k;) ++winners[size_t(k)];
  }
  for (int k = 0; k < 30; ++k) {
    INFO("key " << k);
    CHECK(winners[size_t(k)] == 1);
  }
}
