# Targets of renderer/tracing are declared here (see renderer/CMakeLists.txt).
