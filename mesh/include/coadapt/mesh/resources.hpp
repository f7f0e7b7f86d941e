#pragma once
/// \file resources.hpp
/// Memory budgets: a request that cannot fit is bad input, refused up front
/// with the numbers, instead of a run that swaps, is killed or never ends.

#include <string>

namespace coadapt {

/// Bytes of memory available to this process now: `MemAvailable` of
/// /proc/meminfo, bounded by the address-space limit (RLIMIT_AS) when one is
/// set; physical memory where /proc is missing.
double available_memory_bytes();

/// The largest vertex count that fits in the available memory at
/// `bytes_per_vertex`.
double vertex_budget(double bytes_per_vertex);

/// Throws `InputError` when `vertices` exceeds `vertex_budget(bytes_per_vertex)`;
/// the message starts with `what` and gives the count, the memory it needs
/// and the memory available.
void check_vertex_budget(double vertices, double bytes_per_vertex, const std::string& what);

/// Bytes per vertex of `coadapt remesh` with ACVT: measured peak 359 MB at
/// 299k vertices (≈ 0.85 KiB each beyond the libraries), rounded up.
inline constexpr double kRemeshBytesPerVertex = 1536;

}  // namespace coadapt
