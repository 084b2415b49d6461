#include "pbls/evolution/topology.h"

#include "pbls/base/error.h"
#include "pbls/evolution/csg.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>

namespace pbls {

namespace {

enum : uint8_t { kUnknown = 0, kInside = 1, kOutside = 2 };

// Sizes of the components of the nodes with label `want`, under face
// adjacency (full = false) or full adjacency (full = true); nodes reached
// from the lattice boundary are reported through *touches_boundary.
template <int D>
std::vector<size_t> components(const std::vector<uint8_t>& label, uint8_t want, const std::array<int64_t, D>& n,
                               bool full, std::vector<bool>* touches_boundary, std::vector<size_t>& first) {
  std::array<int64_t, D> stride;
  stride[0] = 1;
  for (int a = 1; a < D; ++a) stride[a] = stride[a - 1] * n[a - 1];
  // Neighbour offsets: the 2D face neighbours, or all 3^D - 1.
  std::vector<std::array<int, D>> offs;
  std::array<int, D> o;
  std::function<void(int)> gen = [&](int a) {
    if (a == D) {
      int nz = 0;
      for (int b = 0; b < D; ++b) nz += o[b] != 0;
      if (nz > 0 && (full || nz == 1)) offs.push_back(o);
      return;
    }
    for (int v = -1; v <= 1; ++v) {
      o[a] = v;
      gen(a + 1);
    }
  };
  gen(0);
  const size_t total = label.size();
  std::vector<char> seen(total, 0);
  std::vector<size_t> sizes;
  std::vector<int64_t> stack;
  for (size_t s = 0; s < total; ++s) {
    if (seen[s] || label[s] != want) continue;
    size_t count = 0;
    bool boundary = false;
    seen[s] = 1;
    stack.push_back(int64_t(s));
    while (!stack.empty()) {
      const int64_t id = stack.back();
      stack.pop_back();
      ++count;
      std::array<int64_t, D> c;
      int64_t rest = id;
      for (int a = 0; a < D; ++a) {
        c[a] = rest % n[a];
        rest /= n[a];
        if (c[a] == 0 || c[a] == n[a] - 1) boundary = true;
      }
      for (const auto& d : offs) {
        int64_t nid = 0;
        bool ok = true;
        for (int a = 0; a < D && ok; ++a) {
          const int64_t v = c[a] + d[a];
          ok = v >= 0 && v < n[a];
          nid += v * stride[a];
        }
        if (!ok || seen[size_t(nid)] || label[size_t(nid)] != want) continue;
        seen[size_t(nid)] = 1;
        stack.push_back(nid);
      }
    }
    sizes.push_back(count);
    first.push_back(s);
    if (touches_boundary) touches_boundary->push_back(boundary);
  }
  return sizes;
}

}  // namespace

template <int D>
ComponentCount count_components(const LevelSet<D>& ls, const ComponentParams& params) {
  if (ls.empty()) throw Error("count_components: the level set has no points");
  if (!(params.cell >= 0.0f) || !std::isfinite(params.cell))
    throw Error("count_components: cell must be non-negative and finite");
  ComponentCount out;
  const float h = params.cell > 0.0f ? params.cell : 0.5f * ls.radius();
  out.cell = h;
  float rmax = ls.radius();
  if (ls.points().has_radius())
    for (float r : ls.points().radius) rmax = std::max(rmax, r);
  const Box<D> b = ls.bounds();
  const Vec<D> lo = b.lo.array() - (rmax + 2.0f * h);
  std::array<int64_t, D> n;
  double total = 1.0;
  for (int a = 0; a < D; ++a) {
    n[a] = int64_t(std::ceil((b.hi[a] + rmax + 2.0f * h - lo[a]) / h)) + 1;
    total *= double(n[a]);
  }
  if (total > double(1u << 31)) throw Error("count_components: lattice too large; use a larger cell");
  out.nodes = size_t(total);
  auto node = [&](size_t id) {
    Vec<D> x;
    for (int a = 0; a < D; ++a) {
      x[a] = lo[a] + h * float(int64_t(id) % n[a]);
      id /= size_t(n[a]);
    }
    return x;
  };

  // Signs where a support reaches.
  std::vector<uint8_t> label(out.nodes, kUnknown);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, out.nodes, 4096), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) {
      const DolbowSample<D> s = ls.template dolbow<kValue>(node(i));
      if (s.valid()) label[i] = s.value < 0.0f ? kInside : kOutside;
    }
  });
  // Unsupported regions: outside when they reach the lattice boundary,
  // else the nearest point's extrapolated sign (one decision per node; the
  // region is enclosed by supported nodes, whose signs it must agree with
  // to matter).
  // Flood the unsupported nodes from the lattice boundary (face adjacency).
  {
    std::array<int64_t, D> stride;
    stride[0] = 1;
    for (int a = 1; a < D; ++a) stride[a] = stride[a - 1] * n[a - 1];
    std::vector<int64_t> stack;
    for (size_t i = 0; i < out.nodes; ++i) {
      if (label[i] != kUnknown) continue;
      ++out.unsupported;
      int64_t rest = int64_t(i);
      bool on_boundary = false;
      for (int a = 0; a < D; ++a) {
        const int64_t c = rest % n[a];
        rest /= n[a];
        on_boundary |= c == 0 || c == n[a] - 1;
      }
      if (on_boundary) {
        label[i] = kOutside;
        stack.push_back(int64_t(i));
      }
    }
    while (!stack.empty()) {
      const int64_t id = stack.back();
      stack.pop_back();
      int64_t rest = id;
      for (int a = 0; a < D; ++a) {
        const int64_t c = rest % n[a];
        rest /= n[a];
        for (int d = -1; d <= 1; d += 2) {
          const int64_t v = c + d;
          if (v < 0 || v >= n[a]) continue;
          const int64_t nid = id + d * stride[a];
          if (label[size_t(nid)] != kUnknown) continue;
          label[size_t(nid)] = kOutside;
          stack.push_back(nid);
        }
      }
    }
  }
  tbb::parallel_for(tbb::blocked_range<size_t>(0, out.nodes, 4096), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i)
      if (label[i] == kUnknown) label[i] = value_or_extrapolate(ls, node(i)) < 0.0f ? kInside : kOutside;
  });

  auto where = [&](size_t id) {
    const Vec<D> x = node(id);
    std::array<float, 3> p{0.0f, 0.0f, 0.0f};
    for (int a = 0; a < D; ++a) p[size_t(a)] = x[a];
    return p;
  };
  // Largest first, each with one of its nodes.
  auto sorted = [&](const std::vector<size_t>& sizes, const std::vector<size_t>& first, const std::vector<bool>* keep,
                    std::vector<size_t>& out_sizes, std::vector<std::array<float, 3>>& out_nodes) {
    std::vector<size_t> order;
    for (size_t k = 0; k < sizes.size(); ++k)
      if (!keep || (*keep)[k]) order.push_back(k);
    std::stable_sort(order.begin(), order.end(), [&](size_t x, size_t y) { return sizes[x] > sizes[y]; });
    for (size_t k : order) {
      out_sizes.push_back(sizes[k]);
      out_nodes.push_back(where(first[k]));
    }
  };
  std::vector<size_t> first_in, first_out;
  const std::vector<size_t> inside = components<D>(label, kInside, n, false, nullptr, first_in);
  sorted(inside, first_in, nullptr, out.bodies, out.body_nodes);
  std::vector<bool> touches;
  const std::vector<size_t> outside = components<D>(label, kOutside, n, true, &touches, first_out);
  std::vector<bool> enclosed(touches.size());
  for (size_t k = 0; k < touches.size(); ++k) enclosed[k] = !touches[k];
  sorted(outside, first_out, &enclosed, out.cavities, out.cavity_nodes);
  return out;
}

template ComponentCount count_components(const LevelSet<2>&, const ComponentParams&);
template ComponentCount count_components(const LevelSet<3>&, const ComponentParams&);

}  // namespace pbls
