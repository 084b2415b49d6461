# Targets of renderer/imaging are declared here (see renderer/CMakeLists.txt).
