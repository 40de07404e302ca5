#include "umbrella/design/target_surface.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <queue>

#include "umbrella/core/error.hpp"

namespace umbrella::design {
using core::TriangleMesh;
using core::Vec3;

namespace {

[[noreturn]] void fail(const std::string& msg) {
  throw GeometryError("target surface: " + msg);
}

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(int n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(int a, int b) { parent[find(a)] = find(b); }
};

using EdgeKey = std::pair<int, int>;
EdgeKey key_of(int a, int b) {
  return {std::min(a, b), std::max(a, b)};
}

/// Faces incident to each undirected edge.
std::map<EdgeKey, std::vector<int>> edge_faces(const TriangleMesh& m) {
  std::map<EdgeKey, std::vector<int>> ef;
  for (int f = 0; f < static_cast<int>(m.faces.size()); ++f)
    for (int k = 0; k < 3; ++k) ef[key_of(m.faces[f][k], m.faces[f][(k + 1) % 3])].push_back(f);
  return ef;
}

/// +1 when face f traverses the edge as a -> b, -1 for b -> a.
int direction(const std::array<int, 3>& f, int a, int b) {
  for (int k = 0; k < 3; ++k) {
    if (f[k] == a && f[(k + 1) % 3] == b) return 1;
    if (f[k] == b && f[(k + 1) % 3] == a) return -1;
  }
  return 0;
}

std::string point_str(const Vec3& p) {
  // Rounded to 0.1 mm; "+ 0.0" turns -0 into 0.
  auto r = [](double x) { return std::round(x * 10) / 10 + 0.0; };
  return str_cat("(", r(p.x()), ", ", r(p.y()), ", ", r(p.z()), ") mm");
}

void check_indices_and_values(const TriangleMesh& m) {
  if (m.faces.empty()) fail("the mesh has no triangles");
  const int nv = static_cast<int>(m.vertices.size());
  for (int i = 0; i < nv; ++i)
    if (!m.vertices[i].allFinite())
      fail(str_cat("vertex ", i, " has a non-finite (NaN or infinite) coordinate"));
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    const auto& t = m.faces[f];
    for (int v : t)
      if (v < 0 || v >= nv) fail(str_cat("face ", f, " names vertex ", v, " but there are ", nv));
    if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0])
      fail(str_cat("face ", f, " is degenerate: it repeats vertex ",
                   t[0] == t[1] || t[0] == t[2] ? t[0] : t[1]));
  }
}

TriangleMesh drop_unreferenced(const TriangleMesh& m, int& removed) {
  std::vector<int> remap(m.vertices.size(), -1);
  TriangleMesh out;
  for (const auto& t : m.faces)
    for (int v : t)
      if (remap[v] < 0) {
        remap[v] = static_cast<int>(out.vertices.size());
        out.vertices.push_back(m.vertices[v]);
      }
  for (const auto& t : m.faces) out.faces.push_back({remap[t[0]], remap[t[1]], remap[t[2]]});
  removed = static_cast<int>(m.vertices.size() - out.vertices.size());
  return out;
}

void check_degenerate(const TriangleMesh& m, double rel, double diag) {
  const double min_area = rel * diag * diag;
  int count = 0, first = -1;
  for (std::size_t f = 0; f < m.faces.size(); ++f) {
    const auto& t = m.faces[f];
    const double a =
        0.5 * (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]).norm();
    if (!(a > min_area)) {
      if (first < 0) first = static_cast<int>(f);
      ++count;
    }
  }
  if (count > 0)
    fail(str_cat(count, " degenerate (zero-area) face", count > 1 ? "s" : "", ", the first is face ", first,
                 " at ", point_str(m.vertices[m.faces[first][0]]), "; remove or repair them"));
}

void check_manifold_edges(const TriangleMesh& m, const std::map<EdgeKey, std::vector<int>>& ef) {
  int count = 0;
  const std::pair<const EdgeKey, std::vector<int>>* first = nullptr;
  for (const auto& e : ef)
    if (e.second.size() > 2) {
      if (!first) first = &e;
      ++count;
    }
  if (count > 0)
    fail(str_cat(count, " non-manifold edge", count > 1 ? "s" : "",
                 " (shared by more than two faces); the first joins vertices ", first->first.first, " and ",
                 first->first.second, " at ", point_str(m.vertices[first->first.first]), " and is shared by ",
                 first->second.size(), " faces"));
}

void check_manifold_vertices(const TriangleMesh& m, const std::map<EdgeKey, std::vector<int>>& ef) {
  const int nv = static_cast<int>(m.vertices.size());
  std::vector<std::vector<int>> vf(nv);
  for (int f = 0; f < static_cast<int>(m.faces.size()); ++f)
    for (int v : m.faces[f]) vf[v].push_back(f);
  int count = 0, first = -1, first_fans = 0;
  for (int v = 0; v < nv; ++v) {
    const auto& faces = vf[v];
    UnionFind uf(static_cast<int>(faces.size()));
    auto local = [&](int f) {
      return static_cast<int>(std::find(faces.begin(), faces.end(), f) - faces.begin());
    };
    for (int f : faces)
      for (int w : m.faces[f]) {
        if (w == v) continue;
        const auto& adj = ef.at(key_of(v, w));
        for (int g : adj) uf.unite(local(f), local(g));
      }
    int fans = 0;
    for (int i = 0; i < static_cast<int>(faces.size()); ++i) fans += uf.find(i) == i;
    if (fans > 1) {
      if (first < 0) {
        first = v;
        first_fans = fans;
      }
      ++count;
    }
  }
  if (count > 0)
    fail(str_cat(count, " non-manifold vertex", count > 1 ? "es" : "",
                 " (faces touching only at a point); the first is vertex ", first, " at ",
                 point_str(m.vertices[first]), " where ", first_fans, " fans of faces meet"));
}

void check_single_component(const TriangleMesh& m, const std::map<EdgeKey, std::vector<int>>& ef) {
  const int nf = static_cast<int>(m.faces.size());
  UnionFind uf(nf);
  for (const auto& e : ef)
    for (int f : e.second) uf.unite(f, e.second.front());
  // Vertex-sharing faces are connected too (no non-manifold vertices remain, so edges suffice).
  std::map<int, int> sizes;
  for (int f = 0; f < nf; ++f) ++sizes[uf.find(f)];
  if (sizes.size() > 1) {
    std::vector<int> s;
    for (const auto& kv : sizes) s.push_back(kv.second);
    std::sort(s.rbegin(), s.rend());
    std::string list;
    for (std::size_t i = 0; i < s.size() && i < 5; ++i) list += str_cat(i ? ", " : "", s[i]);
    fail(str_cat("the mesh has ", sizes.size(), " separate components (faces per component: ", list,
                 s.size() > 5 ? ", ..." : "", "); give one connected surface per file"));
  }
}

/// Flips faces so every interior edge is traversed in opposite directions by its two faces.
int orient_consistently(TriangleMesh& m, const std::map<EdgeKey, std::vector<int>>& ef) {
  const int nf = static_cast<int>(m.faces.size());
  std::vector<int> sign(nf, 0);
  std::vector<std::vector<int>> ff(nf);
  for (const auto& e : ef)
    if (e.second.size() == 2) {
      ff[e.second[0]].push_back(e.second[1]);
      ff[e.second[1]].push_back(e.second[0]);
    }
  int flipped = 0;
  for (int seed = 0; seed < nf; ++seed) {
    if (sign[seed] != 0) continue;
    sign[seed] = 1;
    std::queue<int> q;
    q.push(seed);
    while (!q.empty()) {
      const int f = q.front();
      q.pop();
      for (int g : ff[f]) {
        // Shared edge (a, b): consistent when the two faces traverse it in opposite directions.
        int a = -1, b = -1;
        for (int k = 0; k < 3 && a < 0; ++k) {
          const int x = m.faces[f][k], y = m.faces[f][(k + 1) % 3];
          if (std::find(m.faces[g].begin(), m.faces[g].end(), x) != m.faces[g].end() &&
              std::find(m.faces[g].begin(), m.faces[g].end(), y) != m.faces[g].end()) {
            a = x;
            b = y;
          }
        }
        const int want = -sign[f] * direction(m.faces[f], a, b) * direction(m.faces[g], a, b);
        if (sign[g] == 0) {
          sign[g] = want;
          q.push(g);
        } else if (sign[g] != want) {
          fail(str_cat("the surface is not orientable (like a Moebius strip; found at face ", g, " near ",
                       point_str(m.vertices[m.faces[g][0]]), ")"));
        }
      }
    }
  }
  for (int f = 0; f < nf; ++f)
    if (sign[f] < 0) {
      std::swap(m.faces[f][1], m.faces[f][2]);
      ++flipped;
    }
  return flipped;
}

/// Boundary loops from the boundary half-edges (edges with one face, in that face's direction).
std::vector<std::vector<int>> boundary_loops(const TriangleMesh& m) {
  const auto ef = edge_faces(m);
  std::map<int, int> next;
  for (const auto& e : ef) {
    if (e.second.size() != 1) continue;
    const auto& t = m.faces[e.second.front()];
    const int a = e.first.first, b = e.first.second;
    if (direction(t, a, b) > 0)
      next[a] = b;
    else
      next[b] = a;
  }
  std::vector<std::vector<int>> loops;
  std::map<int, bool> used;
  for (const auto& kv : next) {
    if (used[kv.first]) continue;
    std::vector<int> loop;
    int v = kv.first;
    while (!used[v]) {
      used[v] = true;
      loop.push_back(v);
      auto it = next.find(v);
      if (it == next.end()) break;
      v = it->second;
    }
    loops.push_back(std::move(loop));
  }
  std::sort(loops.begin(), loops.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
  return loops;
}

Vec3 mean_normal(const TriangleMesh& m) {
  Vec3 n = Vec3::Zero();
  for (const auto& t : m.faces)
    n += (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]);
  return n;
}

}  // namespace

void TargetCheckOptions::validate() const {
  UMBRELLA_REQUIRE(
      std::isfinite(degenerate_area_rel) && degenerate_area_rel >= 0 && degenerate_area_rel < 1e-2,
      "degenerate_area_rel must lie in [0, 0.01)");
}

std::vector<int> boundary_loop(const TriangleMesh& mesh) {
  auto loops = boundary_loops(mesh);
  if (loops.size() != 1) fail(str_cat("expected exactly one boundary loop, found ", loops.size()));
  return loops.front();
}

TriangleMesh prepare_target(const TriangleMesh& input, const TargetCheckOptions& options,
                            TargetCheckReport* report) {
  options.validate();
  TargetCheckReport rep;
  check_indices_and_values(input);
  TriangleMesh m = drop_unreferenced(input, rep.unreferenced_vertices_removed);
  if (rep.unreferenced_vertices_removed > 0)
    rep.notes.push_back(str_cat("removed ", rep.unreferenced_vertices_removed, " vertices used by no face"));
  rep.bbox_diagonal = core::bounding_box(m.vertices).diagonal();
  check_degenerate(m, options.degenerate_area_rel, rep.bbox_diagonal);
  const auto ef = edge_faces(m);
  check_manifold_edges(m, ef);
  check_manifold_vertices(m, ef);
  check_single_component(m, ef);
  rep.faces_reoriented = orient_consistently(m, ef);
  if (rep.faces_reoriented > 0)
    rep.notes.push_back(
        str_cat("flipped ", rep.faces_reoriented, " faces to orient the surface consistently"));

  const auto loops = boundary_loops(m);
  if (loops.empty())
    fail(
        "the surface is closed (it has no boundary); cut it open, e.g. remove a cap or a strip, so that it "
        "can be flattened to a disk");
  if (loops.size() > 1) {
    std::string holes;
    for (std::size_t i = 1; i < loops.size() && i <= 5; ++i) {
      Vec3 c = Vec3::Zero();
      for (int v : loops[i]) c += m.vertices[v];
      c /= static_cast<double>(loops[i].size());
      holes += str_cat(i > 1 ? "; " : "", "hole ", i, ": ", loops[i].size(), " boundary edges around ",
                       point_str(c));
    }
    fail(str_cat("the surface has ", loops.size(), " boundary loops, i.e. ", loops.size() - 1, " hole",
                 loops.size() > 2 ? "s" : "", " (", holes, loops.size() > 6 ? "; ..." : "",
                 "); fill the holes so that one boundary loop remains"));
  }
  const long euler =
      static_cast<long>(m.vertices.size()) - static_cast<long>(ef.size()) + static_cast<long>(m.faces.size());
  if (euler != 1)
    fail(str_cat("the surface is not a disk: it has one boundary loop but Euler characteristic ", euler, " (",
                 (1 - euler) / 2, " handle", (1 - euler) / 2 > 1 ? "s" : "", "); cut the handles open"));

  if (options.orient_towards_plus_z && mean_normal(m).z() < 0) {
    for (auto& t : m.faces) std::swap(t[1], t[2]);
    rep.flipped_to_plus_z = true;
    rep.notes.push_back("flipped all faces so that the mean normal points to +z");
  }
  rep.vertices = static_cast<int>(m.vertices.size());
  rep.faces = static_cast<int>(m.faces.size());
  rep.boundary_vertices = static_cast<int>(loops.front().size());
  for (const auto& t : m.faces)
    rep.area += 0.5 * (m.vertices[t[1]] - m.vertices[t[0]]).cross(m.vertices[t[2]] - m.vertices[t[0]]).norm();
  if (report) *report = rep;
  return m;
}

}  // namespace umbrella::design
