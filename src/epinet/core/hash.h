// FNV-1a, the one non-cryptographic hash of the project: the journal's record checksums and the
// file hashes of a manifest (corruption detection, docs/journal.md), a sweep's grid digest and
// its per-point seeds (docs/sweeps.md).
//
//   h_0 = basis,   h_{i+1} = (h_i XOR byte_i) · 1099511628211   (mod 2^64)
//
// (Fowler–Noll–Vo, 64-bit). The standard offset basis is 14695981039346656037; a caller that
// pinned its outputs on another basis passes it (the sweep does, see studies/sweep.cc).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace epinet {

inline constexpr std::uint64_t kFnv1aBasis = 14695981039346656037ull;
inline constexpr std::uint64_t kFnv1aPrime = 1099511628211ull;

std::uint64_t Fnv1a64(std::string_view bytes, std::uint64_t basis = kFnv1aBasis);

// 16 lower-case hex digits of h, most significant first.
std::string Hex16(std::uint64_t h);

// Hex16(Fnv1a64(bytes)): the checksum of a journal record and of a table file.
std::string ContentHash(std::string_view bytes);

}  // namespace epinet
