// tests/server/catch_main.cpp — Catch2's main for the server tests.
#define CATCH_CONFIG_MAIN
#include <catch2/catch.hpp>
