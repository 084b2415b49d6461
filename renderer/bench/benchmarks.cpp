#include "render/bench/benchmarks.h"

namespace pbls::app {

int bench_core(int argc, char** argv);
int bench_convert(int argc, char** argv);
int bench_render(int argc, char** argv);
int bench_frame(int argc, char** argv);
int bench_enright(int argc, char** argv);
int bench_zalesak(int argc, char** argv);
int bench_vortex(int argc, char** argv);
int bench_march(int argc, char** argv);
int bench_poisson(int argc, char** argv);
int bench_vs_openvdb(int argc, char** argv);
int bench_claims(int argc, char** argv);
int bench_chapter7_wcsph(int argc, char** argv);
int bench_chapter7_filter(int argc, char** argv);
int bench_chapter7_walls(int argc, char** argv);
int bench_chapter7_eigen(int argc, char** argv);
int bench_chapter7_poisson(int argc, char** argv);
int bench_fluid_taylor_green(int argc, char** argv);
int bench_fluid_tank(int argc, char** argv);
int bench_fluid_dam_break(int argc, char** argv);
int bench_fluid_speed(int argc, char** argv);
int bench_fluid_volume(int argc, char** argv);

namespace {

const Benchmark kBenchmarks[] = {
    {"core", "MLS fit, Dolbow and neighbour-query throughput; convergence orders", bench_core},
    {"convert", "mesh conversion throughput and stage shares, 1 and all threads", bench_convert},
    {"render", "primary rays on a torus: level sets against fair triangle and OpenVDB baselines", bench_render},
    {"frame", "whole path-traced frames: triangles, a level set and (if installed) Cycles on one scene",
     bench_frame},
    {"enright", "Enright's 3D deformation test: volume loss at t = 1.5 and 3, shape error", bench_enright},
    {"zalesak", "3D Zalesak sphere, one revolution: volume loss, shape error", bench_zalesak},
    {"vortex", "2D single vortex, T = 8: area loss, shape error", bench_vortex},
    {"march", "signed distance marching time over three sizes growing by 10x", bench_march},
    {"poisson", "2D MLS Poisson solve: orders (Dirichlet, periodic), timings, projection divergence cut",
     bench_poisson},
    {"chapter7-wcsph", "thesis sec. 7.6: weakly compressible standing column over c, walls, EOS (--plots DIR)",
     bench_chapter7_wcsph},
    {"chapter7-filter", "thesis sec. 7.7.3 / fig. 7.1: raw and filtered error at a discontinuous Laplacian (--plots DIR)",
     bench_chapter7_filter},
    {"chapter7-walls", "fig. 7.2: one gravity step in a tank with ghost-point walls, hydrostatic error, |u| growth",
     bench_chapter7_walls},
    {"chapter7-eigen", "figs. 7.3, 7.4: eigenvalues of the projection map, periodic, walls, two phases",
     bench_chapter7_eigen},
    {"chapter7-poisson", "MLS Poisson orders 1D/2D/3D (Dirichlet points outside), time per particle per solver",
     bench_chapter7_poisson},
    {"fluid-taylor-green", "incompressible fluid: Taylor-Green energy decay, orders in h and dt", bench_fluid_taylor_green},
    {"fluid-tank", "incompressible fluid: hydrostatic tank at rest for 10 s (pressure, RMS speed)", bench_fluid_tank},
    {"fluid-dam-break", "incompressible fluid: dam break against Martin and Moyce (1952), 2D and 3D",
     bench_fluid_dam_break},
    {"fluid-speed", "incompressible fluid: particle-steps/s per thread, stage shares, 1e4 to 1e5 particles (3D)",
     bench_fluid_speed},
    {"fluid-volume", "fluid scenes: volume of the free surface's level set per frame against frame 0, components",
     bench_fluid_volume},
    {"vs-openvdb", "against OpenVDB at matched resolution: rays, silhouettes, Enright, bytes (--markdown FILE)",
     bench_vs_openvdb},
    {"claims", "frame claims (pbls render, pbls farm): claim + release time per frame on a folder", bench_claims},
};

}  // namespace

std::span<const Benchmark> benchmarks() { return kBenchmarks; }

}  // namespace pbls::app
