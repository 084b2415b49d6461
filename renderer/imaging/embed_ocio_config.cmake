# cmake -DINPUT=config.ocio -DOUTPUT=file.cpp -P embed_ocio_config.cmake
# Writes a C++ source defining pbls::render::shipped_ocio_config() that
# returns the text of INPUT, as a raw string literal.
file(READ "${INPUT}" text)
set(delim "pbls_ocio")
string(FIND "${text}" ")${delim}\"" clash)
if(NOT clash EQUAL -1)
  message(FATAL_ERROR "${INPUT} contains the raw-string delimiter )${delim}\"")
endif()
file(WRITE "${OUTPUT}"
  "// Generated from ${INPUT} by embed_ocio_config.cmake; do not edit.\n"
  "#include \"render/imaging/color.h\"\n\n"
  "namespace pbls::render {\n\n"
  "std::string_view shipped_ocio_config() {\n"
  "  static constexpr char text[] = R\"${delim}(${text})${delim}\";\n"
  "  return {text, sizeof(text) - 1};\n"
  "}\n\n"
  "}  // namespace pbls::render\n")
