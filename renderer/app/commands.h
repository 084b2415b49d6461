/// @file commands.h
/// @brief The subcommands of the `pbls` program. Each takes the arguments
/// after its own name and returns the process exit code; errors are thrown
/// as pbls::Error and printed by main.
#pragma once

#include "render/cli/args.h"

namespace pbls::app {

/// pbls render SCENE.json: exit 0, or 1 (pbls::Error) without writing an image.
int render_scene(int argc, char** argv);
int import_command(int argc, char** argv);
int export_command(int argc, char** argv);
/// pbls diff RENDER REFERENCE: exit 0 pass, 1 fail, 2 usage or input errors.
int diff(int argc, char** argv);
int convert(int argc, char** argv);
/// pbls farm submit|status|plan (farm.cpp).
int farm(int argc, char** argv);

}  // namespace pbls::app
