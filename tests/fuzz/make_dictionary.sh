#!/bin/sh
# Writes scene.dict, the libFuzzer dictionary of fuzz_scene: every quoted
# lower-case name in the shipped scenes, the bad-scene table and the scene
# reader's sources (the keys and type names a scene file can hold), and
# JSON's punctuation and edge values. Run from anywhere after the reader
# learns a key:  tests/fuzz/make_dictionary.sh
set -eu
cd "$(dirname "$0")"
{
  echo "# libFuzzer dictionary for fuzz_scene: every key and type name the scene"
  echo "# files in scenes/ and tests/render/bad_scenes/ and the reader's sources use,"
  echo "# and JSON's punctuation. Regenerate with tests/fuzz/make_dictionary.sh."
  cat ../../scenes/*.json ../render/bad_scenes/*.json ../../renderer/tracing/scene*.cpp |
    grep -o '"[a-z_][a-z_0-9]*"' | sort -u |
    awk '{k = $0; gsub(/"/, "", k); printf "kw_%s=\"\\\"%s\\\"\"\n", k, k}'
  printf 'p_lbrace="{"\np_rbrace="}"\np_lbracket="["\np_rbracket="]"\np_colon=":"\np_comma=","\n'
  printf 'v_true="true"\nv_false="false"\nv_null="null"\nv_big="1e308"\nv_neg="-1"\nv_nan="NaN"\n'
} > scene.dict
