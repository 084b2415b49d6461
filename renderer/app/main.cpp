// pbls: point-based level sets, rendered. The program is a thin dispatcher:
// every subcommand lives in its own file and throws pbls::Error on bad input;
// only this file prints errors and chooses exit codes.
#include "cli.h"
#include "commands.h"

#include "pbls/error.h"

#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

namespace {

struct Entry {
  const char* name;
  const char* summary;
  int (*run)(int, char**);
};

const Entry kBenchmarks[] = {
    {"core", "MLS fit, Dolbow and neighbour-query throughput; convergence orders", pbls::app::bench_core},
    {"convert", "mesh conversion throughput and stage shares, 1 and all threads", pbls::app::bench_convert},
    {"render", "primary rays: level set against Embree triangles on a torus", pbls::app::bench_render},
    {"enright", "Enright's 3D deformation test: volume loss at t = 1.5 and 3, shape error", pbls::app::bench_enright},
    {"zalesak", "3D Zalesak sphere, one revolution: volume loss, shape error", pbls::app::bench_zalesak},
    {"vortex", "2D single vortex, T = 8: area loss, shape error", pbls::app::bench_vortex},
    {"march", "signed distance marching time over three sizes growing by 10x", pbls::app::bench_march},
    {"poisson", "2D MLS Poisson solve: orders (Dirichlet, periodic), timings, projection divergence cut",
     pbls::app::bench_poisson},
    {"vs-openvdb", "against OpenVDB at matched resolution: rays, silhouettes, Enright, bytes (--markdown FILE)",
     pbls::app::bench_vs_openvdb},
};

const Entry kCommands[] = {
    {"render", "render a JSON scene (pbls render SCENE.json [--out DIR] [--spp N] ...)", pbls::app::render_scene},
    {"bench", "run a benchmark and print JSON (pbls bench NAME --json)", nullptr},
    {"import", "OpenVDB level set (.vdb) -> point cache (.ply)", pbls::app::import_command},
    {"export", "point cache or .vdb -> OpenVDB level set (.vdb) or mesh (.obj, .ply, .stl)", pbls::app::export_command},
    {"diff", "noise-aware image comparison (exit 0 same, 1 different, 2 trouble)", pbls::app::diff},
    {"convert", "triangle mesh to a level-set point cache (PLY)", pbls::app::convert},
};

void usage(FILE* f) {
  std::fprintf(f, "usage: pbls COMMAND [ARGS]\n\ncommands:\n");
  for (const auto& c : kCommands) std::fprintf(f, "  %-10s %s\n", c.name, c.summary);
  std::fprintf(f, "\nbenchmarks (pbls bench NAME):\n");
  for (const auto& b : kBenchmarks) std::fprintf(f, "  %-10s %s\n", b.name, b.summary);
}

int dispatch(const Entry* table, size_t n, const char* what, int argc, char** argv) {
  if (argc < 1) {
    usage(stderr);
    return 2;
  }
  for (size_t i = 0; i < n; ++i)
    if (std::strcmp(table[i].name, argv[0]) == 0) return table[i].run(argc - 1, argv + 1);
  std::string valid;
  for (size_t i = 0; i < n; ++i) valid += (valid.empty() ? "" : ", ") + std::string(table[i].name);
  throw pbls::Error(std::string("unknown ") + what + " '" + argv[0] + "'; valid: " + valid);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    usage(argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  try {
    const std::string cmd = argv[1];
    if (cmd == "bench")
      return dispatch(kBenchmarks, std::size(kBenchmarks), "benchmark", argc - 2, argv + 2);
    return dispatch(kCommands, std::size(kCommands), "command", argc - 1, argv + 1);
  } catch (const pbls::app::HelpRequested& e) {
    std::printf("%s\n", e.what());
    return 0;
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
