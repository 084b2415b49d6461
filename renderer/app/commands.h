/// @file commands.h
/// @brief The subcommands of the `pbls` program. Each takes the arguments
/// after its own name and returns the process exit code; errors are thrown
/// as pbls::Error and printed by main.
#pragma once

#include "pbls/error.h"

namespace pbls::app {

/// An error whose command needs an exit code other than main's 1 for
/// pbls::Error (pbls diff exits 1 for "images differ", so its errors exit 2).
class CommandError : public Error {
 public:
  CommandError(const std::string& what, int exit_code) : Error(what), exit_code_(exit_code) {}
  int exit_code() const { return exit_code_; }

 private:
  int exit_code_;
};

int bench_core(int argc, char** argv);
int bench_render(int argc, char** argv);
/// pbls render SCENE.json: exit 0, or 1 (pbls::Error) without writing an image.
int render_scene(int argc, char** argv);
int import_command(int argc, char** argv);
int export_command(int argc, char** argv);
/// pbls diff RENDER REFERENCE: exit 0 pass, 1 fail, 2 usage or input errors.
int diff(int argc, char** argv);
int bench_convert(int argc, char** argv);
int convert(int argc, char** argv);
int bench_enright(int argc, char** argv);
int bench_zalesak(int argc, char** argv);
int bench_vortex(int argc, char** argv);
int bench_march(int argc, char** argv);
int bench_poisson(int argc, char** argv);
int bench_vs_openvdb(int argc, char** argv);

}  // namespace pbls::app
