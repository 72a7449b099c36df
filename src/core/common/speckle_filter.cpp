#include "stereo_terrain_mapping/core/common/speckle_filter.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/core/utility.hpp>

#include "src/core/common/speckle_kernels.h"

namespace stm {
namespace {

int32_t findRoot(int32_t* parent, int32_t i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];  // path halving
    i = parent[i];
  }
  return i;
}

void unite(int32_t* parent, int32_t a, int32_t b) {
  a = findRoot(parent, a);
  b = findRoot(parent, b);
  if (a != b) parent[std::max(a, b)] = std::min(a, b);
}

// The lowest set bit's index, and the word without it.
inline int lowestBit(uint64_t w) { return __builtin_ctzll(w); }

// Row y's runs: maximal stretches in which each pixel is linked to the one before it (a NaN pixel links
// to neither neighbour, so it ends a run and never starts one), from the row's masks. A run starts at a
// valid pixel not linked to its left neighbour and ends before the first pixel after it that is not
// linked to its own (or at the row's end): the k-th start's run ends at the k-th end.
void findRuns(const uint64_t* valid, const uint64_t* linked, int cols, int32_t y, SpeckleScratch::Band* b) {
  const size_t first = b->runs.size(), words = speckle::maskWords(cols);
  for (size_t k = 0; k < words; ++k)
    for (uint64_t s = valid[k] & ~linked[k]; s; s &= s - 1)
      b->runs.push_back({y, static_cast<int32_t>(64 * k) + lowestBit(s), cols});
  size_t run = first;
  uint64_t carry = 0;  // valid bit of the pixel left of the word
  for (size_t k = 0; k < words; ++k) {
    const uint64_t left_valid = (valid[k] << 1) | carry;
    carry = valid[k] >> 63;
    uint64_t e = left_valid & ~linked[k];
    if (k + 1 == words && cols % 64) e &= (uint64_t{1} << (cols % 64)) - 1;  // the row's end is preset
    for (; e; e &= e - 1) b->runs[run++].end = static_cast<int32_t>(64 * k) + lowestBit(e);
  }
  for (size_t k = first; k < b->runs.size(); ++k) b->parent.push_back(static_cast<int32_t>(k));
}

// Whether any bit in [lo, hi) is set.
inline bool anyBit(const uint64_t* words, int lo, int hi) {
  const int w0 = lo / 64, w1 = (hi - 1) / 64;
  const uint64_t low = ~uint64_t{0} << (lo % 64), high = ~uint64_t{0} >> (63 - (hi - 1) % 64);
  if (w0 == w1) return (words[w0] & low & high) != 0;
  if (words[w0] & low) return true;
  for (int w = w0 + 1; w < w1; ++w)
    if (words[w]) return true;
  return (words[w1] & high) != 0;
}

// Joins the runs of two neighbouring rows that hold a vertically linked pair of pixels (`vertical`: the
// lower row's mask of links to the upper one): runs [a0, a1) of the lower row and [b0, b1) of the upper,
// ids offset by offset_a and offset_b in parent. The two rows' runs are walked in step, each overlap
// tested on the mask's words.
void joinRows(const uint64_t* vertical, const SpeckleScratch::Run* runs_a, int32_t a0, int32_t a1,
              const SpeckleScratch::Run* runs_b, int32_t b0, int32_t b1, int32_t offset_a, int32_t offset_b,
              int32_t* parent) {
  int32_t i = a0, j = b0;
  while (i < a1 && j < b1) {
    const SpeckleScratch::Run &a = runs_a[i], &b = runs_b[j];
    const int lo = std::max(a.begin, b.begin), hi = std::min(a.end, b.end);
    if (lo < hi && anyBit(vertical, lo, hi)) unite(parent, i + offset_a, j + offset_b);
    const int32_t step_a = a.end <= b.end, step_b = b.end <= a.end;
    i += step_a;
    j += step_b;
  }
}

void labelBand(const cv::Mat& values, float max_diff, SpeckleScratch::Band* b) {
  const int cols = values.cols;
  const size_t words = speckle::maskWords(cols);
  b->runs.clear();
  b->parent.clear();
  b->row_start.assign(1, 0);
  b->masks.resize(3 * words);
  uint64_t *valid = b->masks.data(), *linked = valid + words, *vertical = linked + words;
  for (int y = b->y0; y < b->y1; ++y) {
    const bool join = y > b->y0;
    speckle::rowMasks(values.ptr<float>(y), join ? values.ptr<float>(y - 1) : nullptr, cols, max_diff, valid, linked,
                      vertical);
    findRuns(valid, linked, cols, y, b);
    b->row_start.push_back(static_cast<int32_t>(b->runs.size()));
    const int i = y - b->y0;
    if (join)
      joinRows(vertical, b->runs.data(), b->row_start[i], b->row_start[i + 1], b->runs.data(), b->row_start[i - 1],
               b->row_start[i], 0, 0, b->parent.data());
  }
}

}  // namespace

int removeSpeckles(cv::Mat* values, int max_size, float max_diff, SpeckleScratch* s) {
  CV_Assert(values->type() == CV_32FC1);
  if (max_size <= 0 || values->empty()) return 0;
  const int rows = values->rows;
  // A band per thread, at least 64 rows each: below that the seams cost more than the threads save.
  const int num_bands = std::clamp(std::min(cv::getNumThreads(), rows / 64), 1, 16);
  s->bands.resize(num_bands);
  for (int i = 0; i < num_bands; ++i) {
    s->bands[i].y0 = rows * i / num_bands;
    s->bands[i].y1 = rows * (i + 1) / num_bands;
  }
  cv::parallel_for_(cv::Range(0, num_bands), [&](const cv::Range& r) {
    for (int i = r.start; i < r.end; ++i) labelBand(*values, max_diff, &s->bands[i]);
  }, num_bands);
  // One numbering for all runs: band i's runs follow band i - 1's.
  std::vector<int32_t> offset(num_bands + 1, 0);
  for (int i = 0; i < num_bands; ++i) offset[i + 1] = offset[i] + static_cast<int32_t>(s->bands[i].runs.size());
  s->parent.resize(offset[num_bands]);
  for (int i = 0; i < num_bands; ++i) {
    const std::vector<int32_t>& p = s->bands[i].parent;
    for (size_t k = 0; k < p.size(); ++k) s->parent[offset[i] + k] = p[k] + offset[i];
  }
  int32_t* parent = s->parent.data();
  for (int i = 1; i < num_bands; ++i) {  // band i's first row against band i - 1's last
    SpeckleScratch::Band &below = s->bands[i], &above = s->bands[i - 1];
    const int y = below.y0;
    const size_t last = above.row_start.size() - 2, words = speckle::maskWords(values->cols);
    uint64_t* m = below.masks.data();
    speckle::rowMasks(values->ptr<float>(y), values->ptr<float>(y - 1), values->cols, max_diff, m, m + words,
                      m + 2 * words);
    joinRows(m + 2 * words, below.runs.data(), below.row_start[0], below.row_start[1], above.runs.data(),
             above.row_start[last], above.row_start[last + 1], offset[i], offset[i - 1], parent);
  }
  // Roots and region sizes: a run's root is found once, and its parent set to it.
  s->size.assign(offset[num_bands], 0);
  for (int i = 0; i < num_bands; ++i) {
    const std::vector<SpeckleScratch::Run>& runs = s->bands[i].runs;
    for (size_t k = 0; k < runs.size(); ++k) {
      const int32_t id = offset[i] + static_cast<int32_t>(k);
      parent[id] = findRoot(parent, id);
      s->size[parent[id]] += runs[k].end - runs[k].begin;
    }
  }
  // The removal, band by band on all cores (each band's runs lie in its own rows).
  std::vector<int> removed_in(num_bands, 0);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  cv::parallel_for_(cv::Range(0, num_bands), [&](const cv::Range& r) {
    for (int i = r.start; i < r.end; ++i) {
      const std::vector<SpeckleScratch::Run>& runs = s->bands[i].runs;
      int removed = 0;
      for (size_t k = 0; k < runs.size(); ++k) {
        if (s->size[parent[offset[i] + k]] > max_size) continue;
        float* row = values->ptr<float>(runs[k].row);
        for (int x = runs[k].begin; x < runs[k].end; ++x) row[x] = nan;
        removed += runs[k].end - runs[k].begin;
      }
      removed_in[i] = removed;
    }
  }, num_bands);
  int removed = 0;
  for (int n : removed_in) removed += n;
  return removed;
}

}  // namespace stm
