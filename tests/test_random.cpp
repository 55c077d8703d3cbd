#include <catch2/catch.hpp>
#include <seqalloc/random.hpp>
TEST_CASE("placeholder") { REQUIRE(seqalloc::Rng(1).next_u64() != 0); }
