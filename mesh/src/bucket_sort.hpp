// A stable counting sort on a small integer key (a vertex index), each
// bucket then ordered within: for edge and element lists, linear in their
// length where a comparison sort of all of them is not, and insensitive to
// the regular orders meshes come in (grids, scans).
#pragma once

#include <algorithm>
#include <cstddef>
#include <utility>
#include <vector>

namespace coadapt::detail {

/// Sorts `items` by (bucket(x), less within a bucket), stably; bucket(x) in
/// [0, n). Returns the bucket starts (n + 1 offsets).
template <class T, class Bucket, class Less>
std::vector<std::size_t> bucket_sort(std::vector<T>& items, std::size_t n, Bucket bucket,
                                     Less less) {
  std::vector<std::size_t> start(n + 1, 0);
  for (const T& x : items) ++start[bucket(x) + 1];
  for (std::size_t b = 0; b < n; ++b) start[b + 1] += start[b];
  std::vector<T> out(items.size());
  std::vector<std::size_t> fill(start.begin(), start.end() - 1);
  for (T& x : items) out[fill[bucket(x)]++] = std::move(x);
  for (std::size_t b = 0; b < n; ++b) {
    // Insertion for the handful a vertex usually has; a fan's apex (a CAD
    // disc, a cone) can have thousands, where insertion is quadratic.
    if (start[b + 1] - start[b] > 32) {
      std::stable_sort(out.begin() + start[b], out.begin() + start[b + 1], less);
      continue;
    }
    for (std::size_t i = start[b] + 1; i < start[b + 1]; ++i)
      for (std::size_t j = i; j > start[b] && less(out[j], out[j - 1]); --j)
        std::swap(out[j], out[j - 1]);
  }
  items.swap(out);
  return start;
}

}  // namespace coadapt::detail
