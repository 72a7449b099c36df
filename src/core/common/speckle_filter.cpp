#include "stereo_terrain_mapping/core/common/speckle_filter.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <opencv2/core/utility.hpp>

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

// Row y's runs: maximal stretches in which each pixel is connected to the one before it. A NaN pixel
// fails the difference test with either neighbour, so it ends a run and never starts one.
void labelRuns(const float* v, int cols, int32_t y, float max_diff, SpeckleScratch::Band* b, int32_t* labels) {
  int x = 0;
  while (x < cols) {
    if (std::isnan(v[x])) {
      labels[x++] = -1;
      continue;
    }
    const int32_t id = static_cast<int32_t>(b->runs.size());
    const int begin = x;
    labels[x++] = id;
    while (x < cols && std::fabs(v[x] - v[x - 1]) <= max_diff) labels[x++] = id;
    b->runs.push_back({y, begin, x});
    b->parent.push_back(id);
  }
}

// Joins the runs of vertically connected pixels of two neighbouring rows (labels in one numbering, offset
// added). Along two overlapping runs the same pair repeats, and is joined once.
void joinRows(const float* v, const float* u, const int32_t* cur, const int32_t* up, int32_t offset_cur,
              int32_t offset_up, int cols, float max_diff, int32_t* parent) {
  int32_t last_a = -1, last_b = -1;
  for (int x = 0; x < cols; ++x) {
    if (!(std::fabs(v[x] - u[x]) <= max_diff)) continue;  // also false where either is NaN
    const int32_t a = cur[x], b = up[x];
    if (a == last_a && b == last_b) continue;
    last_a = a;
    last_b = b;
    unite(parent, a + offset_cur, b + offset_up);
  }
}

void labelBand(const cv::Mat& values, float max_diff, SpeckleScratch::Band* b) {
  const int cols = values.cols;
  b->runs.clear();
  b->parent.clear();
  for (auto& l : b->labels) l.resize(cols);
  for (int y = b->y0; y < b->y1; ++y) {
    int32_t* cur = b->labels[y & 1].data();
    const int32_t* up = b->labels[(y + 1) & 1].data();
    labelRuns(values.ptr<float>(y), cols, y, max_diff, b, cur);
    if (y == b->y0) b->first_labels.assign(cur, cur + cols);
    else joinRows(values.ptr<float>(y), values.ptr<float>(y - 1), cur, up, 0, 0, cols, max_diff, b->parent.data());
  }
  b->last_labels.assign(b->labels[(b->y1 - 1) & 1].begin(), b->labels[(b->y1 - 1) & 1].end());
}

}  // namespace

int removeSpeckles(cv::Mat* values, int max_size, float max_diff, SpeckleScratch* s) {
  CV_Assert(values->type() == CV_32FC1);
  if (max_size <= 0 || values->empty()) return 0;
  const int rows = values->rows, cols = values->cols;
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
  for (int i = 1; i < num_bands; ++i) {
    const int y = s->bands[i].y0;
    joinRows(values->ptr<float>(y), values->ptr<float>(y - 1), s->bands[i].first_labels.data(),
             s->bands[i - 1].last_labels.data(), offset[i], offset[i - 1], cols, max_diff, parent);
  }
  const int32_t num_runs = offset[num_bands];
  s->size.assign(num_runs, 0);
  auto run = [&](int band, size_t k) -> const SpeckleScratch::Run& { return s->bands[band].runs[k]; };
  for (int i = 0; i < num_bands; ++i)
    for (size_t k = 0; k < s->bands[i].runs.size(); ++k) {
      const int32_t id = offset[i] + static_cast<int32_t>(k);
      parent[id] = findRoot(parent, id);
      s->size[parent[id]] += run(i, k).end - run(i, k).begin;
    }
  int removed = 0;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int i = 0; i < num_bands; ++i)
    for (size_t k = 0; k < s->bands[i].runs.size(); ++k) {
      if (s->size[parent[offset[i] + k]] > max_size) continue;
      const SpeckleScratch::Run& r = run(i, k);
      std::fill(values->ptr<float>(r.row) + r.begin, values->ptr<float>(r.row) + r.end, nan);
      removed += r.end - r.begin;
    }
  return removed;
}

}  // namespace stm
