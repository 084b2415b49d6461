// pbls farm submit|status|plan: a sequence on a cluster (README, "Rendering
// on a cluster"; docs/tracing.md, "Sequences on a farm"). The work itself is
// `pbls render`: a simulated sequence's --simulate-only stage, then workers
// that render --from-caches and claim every frame (render/sequence.h), so
// any number of them, started by any scheduler, share one output folder.
// This file writes and submits the Slurm batch scripts, prints the same
// work as plain commands for other farm managers, and reports progress from
// the folder's files. <out>/.pbls-farm/farm.json records what was planned.
#include "render/cli/args.h"
#include "render/cli/program_path.h"
#include "commands.h"

#include "pbls/base/atomic_file.h"
#include "pbls/base/claim.h"
#include "pbls/base/error.h"
#include "render/tracing/pipeline.h"
#include "render/tracing/scene_file.h"
#include "render/tracing/sequence.h"

#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string_view>
#include <vector>

namespace pbls::app {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string quote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-./=:@%+,") ==
                        std::string::npos)
    return s;
  std::string q = "'";
  for (const char c : s) {
    if (c == '\'') q += "'\\''";
    else q += c;
  }
  return q + "'";
}

std::string join(const std::vector<std::string>& words) {
  std::string s;
  for (const std::string& w : words) {
    if (!s.empty()) s += ' ';
    s += quote(w);
  }
  return s;
}

std::string this_program() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw Error("pbls farm: cannot find this program's path (/proc/self/exe): " + ec.message());
  return p.string();
}

// Runs argv, returns (exit code, stdout); stderr passes through.
std::pair<int, std::string> run(const std::vector<std::string>& argv) {
  int out[2];
  if (pipe(out) != 0) throw Error("pbls farm: pipe: " + std::string(std::strerror(errno)));
  const pid_t pid = fork();
  if (pid < 0) throw Error("pbls farm: fork: " + std::string(std::strerror(errno)));
  if (pid == 0) {
    dup2(out[1], 1);
    close(out[0]);
    close(out[1]);
    std::vector<char*> a;
    for (const std::string& s : argv) a.push_back(const_cast<char*>(s.c_str()));
    a.push_back(nullptr);
    execvp(a[0], a.data());
    std::fprintf(stderr, "pbls farm: cannot run %s: %s\n", a[0], std::strerror(errno));
    _exit(127);
  }
  close(out[1]);
  std::string text;
  char b[4096];
  for (ssize_t n; (n = read(out[0], b, sizeof b)) != 0;) {
    if (n < 0) {
      if (errno == EINTR) continue;
      break;
    }
    text.append(b, size_t(n));
  }
  close(out[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return {WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status), text};
}

void write_text(const fs::path& path, const std::string& text, bool executable) {
  write_atomically(path.string(), [&](const std::string& tmp) {
    {
      std::ofstream f(tmp);
      f << text;
      if (!f) throw Error("pbls farm: cannot write " + tmp);
    }
    if (executable) chmod(tmp.c_str(), 0755);
  });
}

// What submit and plan share: the scene, validated, and the work.
struct Plan {
  std::string scene;  ///< absolute
  std::string name;
  fs::path out;       ///< absolute
  render::FrameRange range;
  int total_frames = 0;
  bool simulated = false;
  int tasks = 1;
  std::vector<std::string> render_args;  ///< overrides passed to every worker
  double claim_timeout = 120.0;
};

void add_plan_options(Args& args) {
  args.add_positional("SCENE.json", "the sequence scene");
  args.add_option("--out", "DIR", "the shared output folder (images, point caches, claims, scripts, logs)")
      .required();
  args.add_option("--frames", "N|A-B", "frame N only, or frames A to B inclusive (frames count from 0)")
      .default_text("every frame");
  args.add_option("--tasks", "N", "render workers (a Slurm array of N tasks); each claims frames until none are left")
      .integer(1, 100000)
      .default_text("the frame count, at most 8")
      .excludes("chunk");
  args.add_option("--chunk", "K", "frames per worker: ceil(frames / K) workers")
      .integer(1, 100000)
      .default_text("none");
  args.add_option("--claim-timeout", "SECONDS",
                  "a worker's claim without a heartbeat for this long is taken over (pbls render --claim-timeout); "
                  "must exceed the clock skew between hosts")
      .number(1, 1e9)
      .default_value(120.0);
  args.group("scene overrides, passed to every worker (pbls render --help)");
  args.add_option("--spp", "N", "samples per pixel").integer(1, 1 << 24).default_text("the scene's");
  args.add_option("--resolution", "WxH", "image size in pixels").resolution(65536).default_text("the scene's");
  args.add_option("--seed", "N", "sampler seed").integer(0, LLONG_MAX).default_text("the scene's");
}

// Validates everything before anything is written: the scene (read, not
// built), the frame range, the output folder (created and written to).
Plan make_plan(const Args& args) {
  Plan p;
  p.scene = fs::absolute(args.positional()[0]).lexically_normal().string();
  render::SceneOverrides over;
  if (auto v = args.get_int("spp")) {
    over.spp = int(*v);
    p.render_args.insert(p.render_args.end(), {"--spp", std::to_string(*v)});
  }
  if (auto v = args.get_int("seed")) {
    over.seed = uint64_t(*v);
    p.render_args.insert(p.render_args.end(), {"--seed", std::to_string(*v)});
  }
  if (auto r = args.get_resolution("resolution")) {
    over.width = r->width;
    over.height = r->height;
    p.render_args.insert(p.render_args.end(), {"--resolution", *args.get("resolution")});
  }
  render::LoadOptions probe;
  probe.build = false;
  const render::RenderJob job = render::load_scene(p.scene, over, probe);
  if (!job.sequence) throw Error("pbls farm: " + p.scene + " has no 'sequence' key: a still needs no farm");
  render::check_outputs(job);
  p.name = fs::path(p.scene).stem().string();
  p.total_frames = job.sequence->frames;
  p.simulated = job.sequence->simulation != nullptr;
  p.range = args.get("frames") ? render::parse_frame_range(*args.get("frames"), p.total_frames)
                               : render::FrameRange{0, p.total_frames - 1};
  const int n = p.range.count();
  if (auto t = args.get_int("tasks")) p.tasks = int(std::min<long long>(*t, n));
  else if (auto k = args.get_int("chunk")) p.tasks = int((n + *k - 1) / *k);
  else p.tasks = std::min(n, 8);
  p.claim_timeout = args.number("claim-timeout");
  p.out = fs::absolute(args.value("out")).lexically_normal();
  std::error_code ec;
  fs::create_directories(p.out, ec);
  if (ec) throw Error("pbls farm: cannot create the output folder " + p.out.string() + ": " + ec.message());
  // Writable by this user (root passes access(2), so try a file).
  const std::string probe_file = (p.out / ".pbls-farm-probe.XXXXXX").string();
  std::vector<char> tmpl(probe_file.begin(), probe_file.end());
  tmpl.push_back('\0');
  const int fd = mkstemp(tmpl.data());
  if (fd < 0)
    throw Error("pbls farm: the output folder " + p.out.string() + " is not writable: " + std::strerror(errno));
  close(fd);
  unlink(tmpl.data());
  return p;
}

std::string range_text(int a, int b) { return a == b ? std::to_string(a) : std::to_string(a) + "-" + std::to_string(b); }

std::vector<std::string> simulate_command(const Plan& p, const std::string& exe) {
  std::vector<std::string> c = {exe, "render", p.scene, "--out", p.out.string(), "--frames",
                                range_text(p.range.first, p.range.last), "--simulate-only"};
  c.insert(c.end(), p.render_args.begin(), p.render_args.end());
  return c;
}

std::vector<std::string> render_command(const Plan& p, const std::string& exe, const std::string& frames,
                                        const std::string& worker) {
  std::vector<std::string> c = {exe, "render", p.scene, "--out", p.out.string(), "--frames", frames};
  if (p.simulated) c.push_back("--from-caches");
  char t[32];
  std::snprintf(t, sizeof t, "%g", p.claim_timeout);
  c.insert(c.end(), {"--claim-timeout", t});
  if (!worker.empty()) c.insert(c.end(), {"--worker", worker});
  c.insert(c.end(), p.render_args.begin(), p.render_args.end());
  return c;
}

json plan_json(const Plan& p, const std::string& kind) {
  return {{"scene", p.scene},
          {"name", p.name},
          {"out", p.out.string()},
          {"first_frame", p.range.first},
          {"last_frame", p.range.last},
          {"sequence_frames", p.total_frames},
          {"simulated", p.simulated},
          {"tasks", p.tasks},
          {"claim_timeout", p.claim_timeout},
          {"made_by", kind},
          {"created", (long long)std::time(nullptr)}};
}

// ---------------------------------------------------------------------------

int submit(int argc, char** argv) {
  // --sbatch-arg repeats; the parser takes one value per option, so the
  // repeats are taken out first (and declared below for the help).
  std::vector<std::string> extra;
  std::vector<char*> rest;
  for (int i = 0; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a == "--sbatch-arg" && i + 1 < argc) {
      extra.push_back(argv[++i]);
      continue;
    }
    if (a.rfind("--sbatch-arg=", 0) == 0) {
      extra.emplace_back(a.substr(13));
      continue;
    }
    rest.push_back(argv[i]);
  }
  Args args("pbls farm submit",
            "Writes Slurm batch scripts into <DIR>/.pbls-farm/slurm and submits them with sbatch: for a simulated "
            "sequence, a simulation job that writes every frame's point cache, then a job array of render tasks "
            "that depends on it (afterok). Every task claims frames until none are left, so tasks may be "
            "requeued, cancelled or added. Nothing is written or submitted when the scene, the frames or the "
            "folder is wrong, or sbatch is missing.");
  add_plan_options(args);
  args.group("Slurm");
  args.add_option("--partition", "P", "sbatch --partition").default_text("the cluster's default");
  args.add_option("--time", "T", "sbatch --time, per task (e.g. 2:00:00)").default_text("the partition's limit");
  args.add_option("--cpus-per-task", "C", "sbatch --cpus-per-task; the workers render with C threads")
      .integer(1, 4096)
      .default_text("the cluster's default");
  args.add_option("--sbatch-arg", "ARG", "one more #SBATCH line for both scripts (repeatable)").default_text("none");
  args.add_flag("--dry-run", "write and print the scripts and the sbatch commands, submit nothing");
  args.parse(int(rest.size()), rest.data());
  const bool dry = args.flag("dry-run");
  // Checked before the scene (cheap, and the most common mistake on a
  // machine that is not a submit host).
  std::string sbatch;
  if (!dry) {
    sbatch = find_on_path("sbatch");
    if (sbatch.empty())
      throw Error("pbls farm submit: sbatch is not on the PATH (is this a Slurm submit host?); "
                  "--dry-run writes the scripts without it, pbls farm plan prints plain commands");
  }
  Plan p = make_plan(args);
  std::vector<std::string> sb;
  if (auto v = args.get("partition")) sb.push_back("--partition=" + *v);
  if (auto v = args.get("time")) sb.push_back("--time=" + *v);
  if (auto v = args.get_int("cpus-per-task")) {
    sb.push_back("--cpus-per-task=" + std::to_string(*v));
    p.render_args.insert(p.render_args.end(), {"--threads", std::to_string(*v)});
  }
  for (const std::string& e : extra) sb.push_back(e);

  const std::string exe = this_program();
  const fs::path dir = render::farm_dir(p.out), slurm = dir / "slurm";
  auto script = [&](const std::string& job, const std::string& log, const std::vector<std::string>& more,
                    const std::string& command) {
    std::string s = "#!/bin/sh\n# Written by pbls farm submit for " + p.scene + "\n";
    s += "#SBATCH --job-name=" + job + "\n#SBATCH --output=" + (slurm / log).string() + "\n";
    // Requeued after a node failure or preemption: the frames' claims let the
    // new run continue where the old one stopped.
    s += "#SBATCH --requeue\n";
    for (const std::string& m : more) s += "#SBATCH " + m + "\n";
    for (const std::string& m : sb) s += "#SBATCH " + m + "\n";
    return s + "exec " + command + "\n";
  };
  const std::string sim_script =
      p.simulated ? script("pbls-sim-" + p.name, "simulate-%j.log", {}, join(simulate_command(p, exe))) : "";
  const std::string worker = "$SLURM_ARRAY_TASK_ID/" + std::to_string(p.tasks);
  // The worker argument is expanded by the shell: quoted with double quotes.
  std::string cmd = join(render_command(p, exe, range_text(p.range.first, p.range.last), "@WORKER@"));
  cmd.replace(cmd.find("@WORKER@"), 8, "\"" + worker + "\"");
  const std::string render_script =
      script("pbls-render-" + p.name, "render-%A_%a.log", {"--array=0-" + std::to_string(p.tasks - 1)}, cmd);

  std::error_code ec;
  fs::create_directories(slurm, ec);
  if (ec) throw Error("pbls farm submit: cannot create " + slurm.string() + ": " + ec.message());
  const fs::path sim_path = slurm / "simulate.sh", render_path = slurm / "render.sh";
  if (p.simulated) write_text(sim_path, sim_script, true);
  write_text(render_path, render_script, true);
  json record = plan_json(p, "pbls farm submit");
  record["scripts"] = p.simulated ? json{sim_path.string(), render_path.string()} : json{render_path.string()};

  if (dry) {
    if (p.simulated) std::printf("# %s\n%s\n", sim_path.c_str(), sim_script.c_str());
    std::printf("# %s\n%s\n", render_path.c_str(), render_script.c_str());
    if (p.simulated)
      std::printf("# would run: sbatch --parsable %s\n#            sbatch --parsable --dependency=afterok:<that job> %s\n",
                  sim_path.c_str(), render_path.c_str());
    else
      std::printf("# would run: sbatch --parsable %s\n", render_path.c_str());
    record["dry_run"] = true;
    write_text(dir / "farm.json", record.dump(2) + "\n", false);
    return 0;
  }
  auto job_id = [](const std::string& out) {
    // --parsable: "id" or "id;cluster".
    std::string id = out.substr(0, out.find_first_of(";\n"));
    if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos) return std::string();
    return id;
  };
  // A refused submission leaves no scripts behind.
  auto remove_scripts = [&] {
    std::error_code e;
    fs::remove(sim_path, e);
    fs::remove(render_path, e);
  };
  std::string sim_id;
  if (p.simulated) {
    const auto [code, out] = run({sbatch, "--parsable", sim_path.string()});
    sim_id = job_id(out);
    if (code != 0 || sim_id.empty()) {
      remove_scripts();
      throw Error("pbls farm submit: sbatch refused " + sim_path.string() + " (exit " + std::to_string(code) +
                  "): nothing was submitted");
    }
  }
  std::vector<std::string> r = {sbatch, "--parsable"};
  if (!sim_id.empty()) r.push_back("--dependency=afterok:" + sim_id);
  r.push_back(render_path.string());
  const auto [code, out] = run(r);
  const std::string render_id = job_id(out);
  if (code != 0 || render_id.empty()) {
    if (!sim_id.empty()) run({"scancel", sim_id});
    remove_scripts();
    throw Error("pbls farm submit: sbatch refused " + render_path.string() + " (exit " + std::to_string(code) + ")" +
                (sim_id.empty() ? "" : "; the simulation job " + sim_id + " was cancelled") +
                ": nothing is left submitted");
  }
  record["jobs"] = {{"simulate", sim_id}, {"render", render_id}};
  write_text(dir / "farm.json", record.dump(2) + "\n", false);
  if (!sim_id.empty()) std::printf("submitted simulation job %s\n", sim_id.c_str());
  std::printf("submitted render array %s (%d task%s, frames %s)%s\n", render_id.c_str(), p.tasks,
              p.tasks == 1 ? "" : "s", range_text(p.range.first, p.range.last).c_str(),
              sim_id.empty() ? "" : (" after job " + sim_id).c_str());
  std::printf("progress: pbls farm status %s\n", quote(p.out.string()).c_str());
  return 0;
}

// ---------------------------------------------------------------------------

int plan(int argc, char** argv) {
  Args args("pbls farm plan",
            "Prints one self-contained command per line for another farm manager (OpenCue, Deadline, HTCondor, "
            "GNU parallel): for a simulated sequence the simulation first, which must finish before the rest "
            "start; then one render command per chunk of frames, which may run anywhere, in any order, at once "
            "(they claim their frames). Records the plan in <DIR>/.pbls-farm/farm.json for pbls farm status.");
  add_plan_options(args);
  args.parse(argc, argv);
  const Plan p = make_plan(args);
  const std::string exe = this_program();
  if (p.simulated) std::printf("%s\n", join(simulate_command(p, exe)).c_str());
  const int n = p.range.count();
  for (int t = 0; t < p.tasks; ++t) {
    // Equal shares, the first ones a frame longer when n % tasks != 0.
    const int a = p.range.first + int((long long)n * t / p.tasks);
    const int b = p.range.first + int((long long)n * (t + 1) / p.tasks) - 1;
    std::printf("%s\n", join(render_command(p, exe, range_text(a, b), "")).c_str());
  }
  std::error_code ec;
  fs::create_directories(render::farm_dir(p.out), ec);
  write_text(render::farm_dir(p.out) / "farm.json", plan_json(p, "pbls farm plan").dump(2) + "\n", false);
  return 0;
}

// ---------------------------------------------------------------------------

std::string duration_text(double s) {
  char b[32];
  const long t = long(s + 0.5);
  if (t >= 3600) std::snprintf(b, sizeof b, "%ld h %02ld min", t / 3600, (t / 60) % 60);
  else if (t >= 60) std::snprintf(b, sizeof b, "%ld min %02ld s", t / 60, t % 60);
  else std::snprintf(b, sizeof b, "%.1f s", s);
  return b;
}

// "0-3, 7, 9-10"
std::string frames_text(const std::vector<int>& f) {
  std::string s;
  for (size_t i = 0; i < f.size();) {
    size_t j = i;
    while (j + 1 < f.size() && f[j + 1] == f[j] + 1) ++j;
    if (!s.empty()) s += ", ";
    s += range_text(f[i], f[j]);
    i = j + 1;
  }
  return s.empty() ? "none" : s;
}

int status(int argc, char** argv) {
  Args args("pbls farm status",
            "Reports a farm's progress from its output folder: frames done, claimed (by whom, for how long), "
            "missing and failed, point caches written, the time per frame from the workers' records and an "
            "estimate of the time left.");
  args.add_positional("DIR", "the output folder given to pbls farm submit or plan");
  args.add_flag("--json", "print JSON (for scripts) instead of text");
  args.parse(argc, argv);
  const fs::path out = args.positional()[0];
  const fs::path dir = render::farm_dir(out);
  json plan;
  {
    std::ifstream f(dir / "farm.json");
    if (!f)
      throw Error("pbls farm status: " + (dir / "farm.json").string() +
                  " does not exist: DIR must be a folder given to pbls farm submit or plan");
    try {
      plan = json::parse(f);
    } catch (const std::exception& e) {
      throw Error("pbls farm status: " + (dir / "farm.json").string() + ": " + e.what());
    }
  }
  const std::string name = plan.value("name", "");
  const int first = plan.value("first_frame", 0), last = plan.value("last_frame", -1);
  const bool simulated = plan.value("simulated", false);
  const ClaimDirectory claims(dir / "claims", plan.value("claim_timeout", 120.0));

  // Records: seconds per frame (the last record of a frame counts).
  std::map<int, double> seconds;
  std::map<int, int> renders;
  {
    std::error_code ec;
    for (fs::directory_iterator it(dir / "records", ec), end; !ec && it != end; it.increment(ec)) {
      std::ifstream f(it->path());
      try {
        const json r = json::parse(f);
        const int k = r.at("frame").get<int>();
        seconds[k] = r.value("build_seconds", 0.0) + r.value("render_seconds", 0.0);
        ++renders[k];
      } catch (const std::exception&) {
        // A record being written (atomically, so only a foreign file): ignored.
      }
    }
  }
  std::vector<int> done, missing, failed;
  int caches = 0;
  json claimed = json::array();
  int live = 0;
  for (int k = first; k <= last; ++k) {
    std::error_code ec;
    const bool has_images = fs::exists(render::frame_file(out, name, k, "exr"), ec) &&
                            fs::exists(render::frame_file(out, name, k, "png"), ec);
    if (simulated && fs::exists(render::frame_file(out, name, k, "ply"), ec)) ++caches;
    if (has_images) {
      done.push_back(k);
      continue;
    }
    const std::string key = render::frame_key(name, k);
    const ClaimState s = claims.state(key);
    if (s.claimed) {
      live += !s.stale;
      claimed.push_back({{"frame", k},
                         {"by", s.holder.text()},
                         {"host", s.holder.host},
                         {"pid", s.holder.pid},
                         {"job", s.holder.job},
                         {"seconds", s.holder.start > 0 ? double(std::time(nullptr) - s.holder.start) : 0.0},
                         {"heartbeat_age", s.age_seconds},
                         {"generation", s.generation},
                         {"stale", s.stale},
                         {"why_stale", s.why_stale}});
    } else if (fs::exists(claims.dir() / (key + ".failed"), ec)) {
      failed.push_back(k);
    } else {
      missing.push_back(k);
    }
  }
  std::vector<double> t;
  for (const auto& [k, s] : seconds) t.push_back(s);
  std::sort(t.begin(), t.end());
  const double median = t.empty() ? 0.0 : (t[(t.size() - 1) / 2] + t[t.size() / 2]) / 2.0;
  const int remaining = int(claimed.size() + missing.size() + failed.size());
  // Remaining frames over the workers rendering now (one if none is).
  const double left = median * remaining / std::max(1, live);
  std::vector<int> duplicated;
  for (const auto& [k, n] : renders)
    if (n > 1) duplicated.push_back(k);
  json failures = json::array();
  for (const int k : failed) {
    std::ifstream f(claims.dir() / (render::frame_key(name, k) + ".failed"));
    std::string why;
    std::getline(f, why);
    failures.push_back({{"frame", k}, {"error", why}});
  }
  if (args.flag("json")) {
    json j = {{"scene", plan.value("scene", "")},
              {"first_frame", first},
              {"last_frame", last},
              {"frames", last - first + 1},
              {"done", done},
              {"claimed", claimed},
              {"missing", missing},
              {"failed", failures},
              {"rendered_more_than_once", duplicated},
              {"seconds_per_frame_median", median},
              {"seconds_per_frame", seconds},
              {"estimated_seconds_left", left},
              {"jobs", plan.value("jobs", json::object())}};
    if (simulated) j["point_caches"] = caches;
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  std::printf("%s: frames %s\n", plan.value("scene", "").c_str(), range_text(first, last).c_str());
  if (simulated) std::printf("  point caches  %d of %d\n", caches, last - first + 1);
  std::printf("  done     %4zu  %s\n", done.size(), frames_text(done).c_str());
  std::printf("  claimed  %4zu\n", claimed.size());
  for (const json& c : claimed)
    std::printf("           frame %d by %s for %s%s\n", c["frame"].get<int>(), c["by"].get<std::string>().c_str(),
                duration_text(c["seconds"].get<double>()).c_str(),
                c["stale"].get<bool>() ? (", stale: " + c["why_stale"].get<std::string>()).c_str() : "");
  std::printf("  missing  %4zu  %s\n", missing.size(), frames_text(missing).c_str());
  std::printf("  failed   %4zu  %s\n", failed.size(), frames_text(failed).c_str());
  for (const json& f : failures)
    std::printf("           frame %d: %s\n", f["frame"].get<int>(), f["error"].get<std::string>().c_str());
  if (!t.empty())
    std::printf("  time per frame %s (median of %zu), about %s left with %d worker%s\n", duration_text(median).c_str(),
                t.size(), duration_text(left).c_str(), std::max(1, live), std::max(1, live) == 1 ? "" : "s");
  if (!duplicated.empty()) std::printf("  rendered more than once: %s\n", frames_text(duplicated).c_str());
  return 0;
}

}  // namespace

int farm(int argc, char** argv) {
  const std::string_view a = argc > 0 ? std::string_view(argv[0]) : std::string_view();
  if (a == "submit") return submit(argc - 1, argv + 1);
  if (a == "status") return status(argc - 1, argv + 1);
  if (a == "plan") return plan(argc - 1, argv + 1);
  Args args("pbls farm",
            "A sequence on a render farm: pbls farm submit SCENE.json --out DIR (Slurm), pbls farm status DIR, "
            "pbls farm plan SCENE.json --out DIR (commands for other farm managers). "
            "pbls farm ACTION --help describes each.");
  args.add_positional("ACTION", "submit, status or plan").choices({"submit", "status", "plan"});
  args.parse(argc, argv);
  return 2;  // not reached: a valid ACTION was dispatched above
}

}  // namespace pbls::app
