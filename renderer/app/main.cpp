// pbls: point-based level sets, rendered. The program is a thin dispatcher:
// every subcommand lives in its own file and throws pbls::Error on bad input;
// only this file prints errors and chooses exit codes.
#include "render/cli/args.h"
#include "commands.h"
#include "render/bench/benchmarks.h"

#include "pbls/base/error.h"
#include "pbls/base/interrupt.h"

#include <cstdio>
#include <cstring>
#include <span>
#include <exception>
#include <string>

namespace {

// A subcommand has the same shape as a benchmark: name, one line, entry point.
using Entry = pbls::app::Benchmark;

const Entry kCommands[] = {
    {"render", "render a JSON scene (pbls render SCENE.json [--out DIR] [--spp N] ...)", pbls::app::render_scene},
    {"farm", "a sequence on a cluster: Slurm scripts, status, plain commands (pbls farm submit|status|plan)",
     pbls::app::farm},
    {"bench", "run a benchmark and print JSON (pbls bench NAME --json)", nullptr},
    {"import", "OpenVDB level set (.vdb) -> point cache (.ply)", pbls::app::import_command},
    {"export", "point cache or .vdb -> OpenVDB level set (.vdb) or mesh (.obj, .ply, .stl)", pbls::app::export_command},
    {"diff", "noise-aware image comparison (exit 0 same, 1 different, 2 trouble)", pbls::app::diff},
    {"convert", "triangle mesh to a level-set point cache (PLY)", pbls::app::convert},
};

void usage(FILE* f) {
  std::fprintf(f, "usage: pbls COMMAND [ARGS]   (pbls COMMAND --help describes its arguments)\n\ncommands:\n");
  for (const auto& c : kCommands) std::fprintf(f, "  %-10s %s\n", c.name, c.summary);
  std::fprintf(f, "\nbenchmarks (pbls bench NAME [--json]; pbls bench NAME --help describes its options):\n");
  for (const auto& b : pbls::app::benchmarks()) std::fprintf(f, "  %-10s %s\n", b.name, b.summary);
}

int dispatch(std::span<const Entry> table, const char* what, int argc, char** argv) {
  if (argc < 1) {
    usage(stderr);
    return 2;
  }
  for (const Entry& e : table)
    if (std::strcmp(e.name, argv[0]) == 0) return e.run(argc - 1, argv + 1);
  std::string valid;
  for (const Entry& e : table) valid += (valid.empty() ? "" : ", ") + std::string(e.name);
  throw pbls::Error(std::string("unknown ") + what + " '" + argv[0] + "'; valid: " + valid);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    usage(argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  // SIGINT and SIGTERM stop a render between tiles (pbls/base/interrupt.h).
  pbls::install_interrupt_handler();
  try {
    const std::string cmd = argv[1];
    if (cmd == "bench") {
      if (argc == 3 && (std::strcmp(argv[2], "--help") == 0 || std::strcmp(argv[2], "-h") == 0)) {
        usage(stdout);
        return 0;
      }
      return dispatch(pbls::app::benchmarks(), "benchmark", argc - 2, argv + 2);
    }
    return dispatch(kCommands, "command", argc - 1, argv + 1);
  } catch (const pbls::app::HelpRequested& e) {
    std::printf("%s\n", e.what());
    return 0;
  } catch (const pbls::Interrupted& e) {
    // Outputs are written atomically: what was finished is kept, the image
    // in progress was not written. 128 + the signal, as a shell reports it.
    std::fprintf(stderr, "pbls: %s: stopped; finished outputs are kept and nothing partial was written\n", e.what());
    return 128 + e.signal();
  } catch (const pbls::app::CommandError& e) {
    std::fprintf(stderr, "pbls: error: %s\n", e.what());
    return e.exit_code();
  } catch (const pbls::Error& e) {
    std::fprintf(stderr, "pbls: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pbls: internal error: %s\n", e.what());
    return 3;
  }
}
