# Test suite of this module (pbls_add_test_suite, see tests/CMakeLists.txt).
