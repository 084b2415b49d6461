# Targets of renderer/shading are declared here (see renderer/CMakeLists.txt).
