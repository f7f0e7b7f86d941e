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

/// Tunes glibc's allocator for the remesher's large arrays: blocks up to
/// 32 MiB come from the heap instead of fresh mmap()s, freed memory up to
/// 1 GiB stays in the process and the heap grows 64 MiB at a time. Each
/// fresh mapping is zero-filled page by page by the kernel on first touch,
/// a cost the remesher's large arrays would otherwise pay again and again.
/// The peak memory is that of the run. A setting given in the environment
/// (MALLOC_MMAP_THRESHOLD_, MALLOC_TRIM_THRESHOLD_, MALLOC_TOP_PAD_) is kept.
/// Process-wide: the executables call it first thing; a no-op elsewhere.
void tune_allocator();

/// Returns the allocator's free memory to the system (glibc `malloc_trim`;
/// a no-op elsewhere). Run before each of two loops that are timed against
/// each other: with `tune_allocator` the first keeps its heap, and the
/// second would reuse memory the first paid the page faults for.
void release_free_memory();

/// Bytes per vertex of `coadapt remesh` with ACVT: measured peak 359 MB at
/// 299k vertices (≈ 0.85 KiB each beyond the libraries), rounded up.
inline constexpr double kRemeshBytesPerVertex = 1536;

}  // namespace coadapt
