// FNV-1a (core/hash.h): the published 64-bit test vectors, the hex form, and the basis parameter
// the sweep's grid digests and seeds are pinned on.
#include <gtest/gtest.h>

#include "epinet/core/hash.h"

namespace epinet {
namespace {

struct Vector {
  const char* name;
  const char* bytes;
  const char* hash;
};

class Fnv1aVectors : public ::testing::TestWithParam<Vector> {};

// The published FNV-1a 64 test vectors (Fowler–Noll–Vo reference page).
TEST_P(Fnv1aVectors, ContentHashIsThePublishedValue) { EXPECT_EQ(ContentHash(GetParam().bytes), GetParam().hash); }

INSTANTIATE_TEST_SUITE_P(Published, Fnv1aVectors,
                         ::testing::Values(Vector{"empty", "", "cbf29ce484222325"}, Vector{"a", "a", "af63dc4c8601ec8c"},
                                           Vector{"foobar", "foobar", "85944171f73967e8"}),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(Fnv1a64, EmptyInputIsTheBasis) { EXPECT_EQ(Fnv1a64("", 12345u), 12345u); }

TEST(Fnv1a64, OtherBasisGivesThePinnedDigest) {
  // A grid's canonical text from the basis 1469598103934665603 (the sweep's): the grid_digest a
  // sweep of that grid records in its manifest, recomputed independently in Python.
  const char* grid = R"({"axes":[{"n":[4,6]},{"sigma2":[0.01,0.001]}],"base":{"plant":"pointmass"},"seeds":2})";
  EXPECT_EQ(Fnv1a64(grid, 1469598103934665603ull), 0x3543d7bba41877f9ull);
}

TEST(Hex16, PadsWithLeadingZeros) { EXPECT_EQ(Hex16(0xabcu), "0000000000000abc"); }

}  // namespace
}  // namespace epinet
