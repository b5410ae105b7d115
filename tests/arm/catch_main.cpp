// Catch2's main, compiled here: Debian's Catch2WithMain library is built for the host alone.
#define CATCH_CONFIG_MAIN
#include <catch2/catch.hpp>
