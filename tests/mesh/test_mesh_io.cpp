// Loading meshes with assimp: formats, polygons, merged vertices, and the
// messages for files that cannot be used.
#include "mesh_test_util.h"

#include "pbls/base/error.h"
#include "pbls/mesh/generate.h"
#include "pbls/mesh/repair.h"

#include <doctest/doctest.h>

#include <cmath>

using namespace pbls;
using mesh_test::write_text;

namespace {

// The message of the pbls::Error that f throws ("" if none).
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace

TEST_CASE("load: OBJ quads with per-corner normals become a closed triangle mesh") {
  // Each quad corner carries its own normal and texture coordinate, so assimp
  // sees 24 distinct corners; only positions may decide the merge.
  const std::string path = write_text("cube_quads.obj", R"(v -1 -1 -1
v 1 -1 -1
v 1 1 -1
v -1 1 -1
v -1 -1 1
v 1 -1 1
v 1 1 1
v -1 1 1
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 -1
vn 0 0 1
vn 0 -1 0
vn 0 1 0
vn -1 0 0
vn 1 0 0
f 1/1/1 4/2/1 3/3/1 2/4/1
f 5/1/2 6/2/2 7/3/2 8/4/2
f 1/1/3 2/2/3 6/3/3 5/4/3
f 4/1/4 8/2/4 7/3/4 3/4/4
f 1/1/5 5/2/5 8/3/5 4/4/5
f 2/1/6 3/2/6 7/3/6 6/4/6
)");
  MeshReport rep;
  const TriangleMesh m = load_mesh(path, &rep);
  CHECK(m.num_vertices() == 8);
  CHECK(m.num_faces() == 12);
  CHECK(rep.polygons_split == 6);
  CHECK(rep.boundary_edges == 0);
  CHECK(rep.non_manifold_edges == 0);
  CHECK(rep.closed());
  CHECK(rep.faces_reoriented == 0);
  CHECK(rep.patches_inverted == 0);
}

TEST_CASE("load: an STL triangle soup is welded into a closed tetrahedron") {
  const std::string path = write_text("tetra.stl", R"(solid t
facet normal 0 0 -1
outer loop
vertex 0 0 0
vertex 0 1 0
vertex 1 0 0
endloop
endfacet
facet normal 0 -1 0
outer loop
vertex 0 0 0
vertex 1 0 0
vertex 0 0 1
endloop
endfacet
facet normal -1 0 0
outer loop
vertex 0 0 0
vertex 0 0 1
vertex 0 1 0
endloop
endfacet
facet normal 1 1 1
outer loop
vertex 1 0 0
vertex 0 1 0
vertex 0 0 1
endloop
endfacet
endsolid t
)");
  MeshReport rep;
  const TriangleMesh m = load_mesh(path, &rep);
  CHECK(m.num_vertices() == 4);
  CHECK(m.num_faces() == 4);
  CHECK(rep.vertices_merged == 8);
  CHECK(rep.closed());
}

TEST_CASE("load: parts that assimp keeps apart (one per material) are welded") {
  const std::string path = write_text("two_materials.obj", R"(v 0 0 0
v 1 0 0
v 0 1 0
v 0 0 1
usemtl red
f 1 3 2
f 1 2 4
usemtl blue
f 1 4 3
f 2 3 4
)");
  MeshReport rep;
  const TriangleMesh m = load_mesh(path, &rep);
  CHECK(m.num_vertices() == 4);
  CHECK(rep.closed());
}

TEST_CASE("load: OFF and PLY round trips of a generated box") {
  const TriangleMesh box = make_box_mesh(Vec3d(0, 0, 0), Vec3d(1, 2, 3), 3);
  const std::string off = mesh_test::temp_path("box.off");
  write_off(off, box);
  MeshReport rep;
  const TriangleMesh a = load_mesh(off, &rep);
  CHECK(a.num_vertices() == box.num_vertices());
  CHECK(a.num_faces() == box.num_faces());
  CHECK(rep.closed());
  CHECK(a.bounds().max().isApprox(Vec3d(1, 2, 3)));
  const std::string ply = write_text("quad.ply", R"(ply
format ascii 1.0
element vertex 4
property float x
property float y
property float z
element face 1
property list uchar int vertex_indices
end_header
0 0 0
1 0 0
1 1 0
0 1 0
4 0 1 2 3
)");
  const TriangleMesh q = load_mesh(ply, &rep);
  CHECK(q.num_faces() == 2);
  CHECK(rep.polygons_split == 1);
  CHECK(rep.boundary_edges == 4);
  CHECK(q.total_area() == doctest::Approx(1.0));
}

TEST_CASE("bad mesh: a missing file names the path and assimp's reason") {
  const std::string msg = error_of([] { read_mesh("/nonexistent/dir/part.obj"); });
  CHECK(contains(msg, "/nonexistent/dir/part.obj: cannot read mesh: "));
  CHECK(contains(msg, "Unable to open file"));
}

TEST_CASE("bad mesh: an unreadable file names the path and assimp's reason") {
  const std::string path = write_text("garbage.off", "this is not a mesh\n");
  const std::string msg = error_of([&] { read_mesh(path); });
  CHECK(contains(msg, path + ": cannot read mesh: "));
  CHECK(contains(msg, "OFF"));
}

TEST_CASE("bad mesh: an empty mesh is refused with a message") {
  const std::string empty = write_text("empty.off", "OFF\n0 0 0\n");
  const std::string msg = error_of([&] { read_mesh(empty); });
  CHECK(contains(msg, empty + ": cannot read mesh: "));
  // A file of lines only has vertices and faces but no triangle.
  const std::string lines = write_text("lines.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n");
  CHECK(error_of([&] { read_mesh(lines); }) == lines + ": the file holds no triangles");
}

TEST_CASE("bad mesh: a non-finite coordinate names the vertex") {
  const std::string nan_off = write_text("nan.off", "OFF\n5 2 0\n0 0 0\n1 0 0\n0 1 0\nnan 1 1\n1 1 0\n3 0 1 2\n4 1 4 3 2\n");
  const std::string msg = error_of([&] { read_mesh(nan_off); });
  CHECK(contains(msg, nan_off + ": vertex 3 has a non-finite coordinate"));
  CHECK(contains(msg, "nan"));
  const std::string inf_ply = write_text("inf.ply", R"(ply
format ascii 1.0
element vertex 4
property float x
property float y
property float z
element face 2
property list uchar int vertex_indices
end_header
0 0 0
1 0 0
1 1 0
0 1 inf
3 0 1 2
3 0 2 3
)");
  CHECK(contains(error_of([&] { read_mesh(inf_ply); }), inf_ply + ": vertex 3 has a non-finite coordinate"));
}

TEST_CASE("load with shading: per-corner normals and texture coordinates survive the position weld") {
  // Every quad of the cube gives its corners its own normal (the side's) and
  // texture coordinates (vt 1..4 in its corner order), so each position has
  // three normals and up to three uvs: only per-corner attributes keep them.
  const std::string path = write_text("cube_shading.obj", R"(v -1 -1 -1
v 1 -1 -1
v 1 1 -1
v -1 1 -1
v -1 -1 1
v 1 -1 1
v 1 1 1
v -1 1 1
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 -1
vn 0 0 1
vn 0 -1 0
vn 0 1 0
vn -1 0 0
vn 1 0 0
f 1/1/1 4/2/1 3/3/1 2/4/1
f 5/1/2 6/2/2 7/3/2 8/4/2
f 1/1/3 2/2/3 6/3/3 5/4/3
f 4/1/4 8/2/4 7/3/4 3/4/4
f 1/1/5 5/2/5 8/3/5 4/4/5
f 2/1/6 3/2/6 7/3/6 6/4/6
)");
  const int quads[6][4] = {{1, 4, 3, 2}, {5, 6, 7, 8}, {1, 2, 6, 5}, {4, 8, 7, 3}, {1, 5, 8, 4}, {2, 3, 7, 6}};
  const Vec3d normal[6] = {{0, 0, -1}, {0, 0, 1}, {0, -1, 0}, {0, 1, 0}, {-1, 0, 0}, {1, 0, 0}};
  const Vec2f uv[4] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  const Vec3d file_vertex[9] = {{}, {-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1},
                                {-1, -1, 1}, {1, -1, 1}, {1, 1, 1}, {-1, 1, 1}};
  MeshShading shading;
  const TriangleMesh m = read_mesh(path, nullptr, &shading);
  REQUIRE(m.num_faces() == 12);
  CHECK(m.num_vertices() == 8);
  REQUIRE(shading.normals.size() == 36);
  REQUIRE(shading.uvs.size() == 36);
  for (size_t f = 0; f < m.num_faces(); ++f) {
    CAPTURE(f);
    // The side this triangle came from: the one whose normal is its own.
    const Vec3d n = m.area_vector(f).normalized();
    int side = 0;
    while (side < 5 && !(n - normal[side]).isZero(1e-12)) ++side;
    REQUIRE(n.isApprox(normal[side]));
    for (int k = 0; k < 3; ++k) {
      CHECK(shading.normals[3 * f + size_t(k)].cast<double>().isApprox(normal[side]));
      int corner = 0;
      while (corner < 3 && file_vertex[quads[side][corner]] != m.corner(f, k)) ++corner;
      REQUIRE(file_vertex[quads[side][corner]] == m.corner(f, k));
      CHECK(shading.uvs[3 * f + size_t(k)] == uv[corner]);
    }
  }
}

TEST_CASE("load with shading: a file without normals gets the mean of the unit face normals at each vertex") {
  // Each corner of the box touches faces of three sides, one or two
  // triangles per side, of three different areas: the mean differs from
  // every face normal there and from the area-weighted mean. As OBJ, whose
  // reader gives assimp one vertex per face corner: for readers that share
  // vertices (OFF, PLY) assimp's aiProcess_GenSmoothNormals gives each
  // vertex the normal of one of its faces instead (mesh.h).
  const TriangleMesh box = make_box_mesh(Vec3d(0, 0, 0), Vec3d(1, 2, 3), 1);
  std::string text;
  auto index = [](uint32_t i) { return " " + std::to_string(i + 1); };
  for (const Vec3d& v : box.vertices)
    text += "v " + std::to_string(v.x()) + " " + std::to_string(v.y()) + " " + std::to_string(v.z()) + "\n";
  for (const Face& f : box.faces) text += "f" + index(f[0]) + index(f[1]) + index(f[2]) + "\n";
  const std::string obj = write_text("box_normals.obj", text);
  MeshShading shading;
  const TriangleMesh m = read_mesh(obj, nullptr, &shading);
  REQUIRE(shading.normals.size() == 3 * m.num_faces());
  CHECK(shading.uvs.empty());
  std::vector<Vec3d> sum(m.num_vertices(), Vec3d::Zero()), area_sum(m.num_vertices(), Vec3d::Zero());
  for (size_t f = 0; f < m.num_faces(); ++f)
    for (uint32_t v : m.faces[f]) {
      sum[v] += m.area_vector(f).normalized();
      area_sum[v] += m.area_vector(f);
    }
  size_t not_flat = 0, not_area_weighted = 0;
  for (size_t f = 0; f < m.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = m.faces[f][size_t(k)];
      const Vec3d got = shading.normals[3 * f + size_t(k)].cast<double>();
      CHECK((got - sum[v].normalized()).norm() < 1e-6);
      not_flat += (got - m.area_vector(f).normalized()).norm() > 0.1;
      not_area_weighted += (got - area_sum[v].normalized()).norm() > 1e-3;
    }
  CHECK(not_flat == 36);
  CHECK(not_area_weighted == 36);
}

TEST_CASE("load with shading: an attribute some parts lack is left out for all, and the geometry is unchanged") {
  // Texture coordinates on the first material's faces only.
  const std::string path = write_text("half_uvs.obj", R"(v 0 0 0
v 1 0 0
v 0 1 0
v 0 0 1
vt 0 0
vt 1 0
vt 0 1
usemtl red
f 1/1 3/3 2/2
f 1/1 2/2 4/3
usemtl blue
f 1 4 3
f 2 3 4
)");
  MeshShading shading;
  MeshReport rep;
  const TriangleMesh m = read_mesh(path, &rep, &shading);
  const TriangleMesh plain = read_mesh(path);
  CHECK(shading.uvs.empty());
  CHECK(shading.normals.size() == 12);
  CHECK(m.num_vertices() == 4);
  CHECK(rep.triangles == 4);
  REQUIRE(m.num_faces() == plain.num_faces());
  for (size_t f = 0; f < m.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) CHECK(m.corner(f, k) == plain.corner(f, k));
}

// Damaged OFF and PLY files are refused by our own check before assimp sees
// them (pbls/mesh/mesh_precheck.h): assimp 5.2.4 crashed on one such OFF
// file and looped forever on one such PLY header (both found by fuzz_mesh,
// kept in tests/fuzz/regressions/mesh/). Each message names the line.
TEST_CASE("bad mesh: damaged OFF files are refused with the line, the vertex or the face") {
  struct Case {
    std::string text;
    const char* message;  // after "PATH: "
  };
  const Case cases[] = {
      {"", "cannot read mesh: OFF the file is empty"},
      {"# only a comment\n", "cannot read mesh: OFF the file is empty"},
      {"OFF1\n4 0 1 2 3\n", "cannot read mesh: OFF line 1: not an OFF file: it starts with 'OFF1' (expected the OFF "
                            "keyword or the vertex and face counts)"},
      {"4OFF\n1 1 0\n", "cannot read mesh: OFF line 1: the header '4OFF' declares homogeneous or n-dimensional "
                        "vertices, which are not supported"},
      {"XOFF\n1 1 0\n", "cannot read mesh: OFF line 1: the header 'XOFF' is not [ST][C][N]OFF"},
      {"OFF BINARY\n", "cannot read mesh: OFF line 1: binary OFF is not supported (only ASCII)"},
      {"OFF\n", "cannot read mesh: OFF the file ends before the vertex and face counts"},
      {"OFF\n3 x 0\n", "cannot read mesh: OFF line 2: expected the counts 'vertices faces [edges]' as integers "
                       "below 2^32"},
      {"OFF\n3 1 0 7\n", "cannot read mesh: OFF line 2: expected the counts 'vertices faces [edges]' as integers "
                         "below 2^32"},
      {"OFF\n4294967296 1 0\n", "cannot read mesh: OFF line 2: expected the counts 'vertices faces [edges]' as "
                                "integers below 2^32"},
      {"OFF\n3 0 0\n", "cannot read mesh: OFF line 2: the file declares no faces"},
      {"OFF\n3 1 0\n0 0 0\n1 0 0\n", "cannot read mesh: OFF the file ends after 2 of the 3 vertices it declares"},
      {"OFF\n3 1 0\n0 0 0\n1 0\n0 1 0\n3 0 1 2\n", "cannot read mesh: OFF line 4: vertex 1 has 2 numbers, needs 3"},
      {"OFF\n3 1 0\n0 0 0\n1 0x1p3 0\n0 1 0\n3 0 1 2\n",
       "cannot read mesh: OFF line 4: vertex 1: '0x1p3' is not a number"},
      {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1e999 0\n3 0 1 2\n",
       "vertex 2 has a non-finite coordinate (0, 1e999, 0) on line 5"},
      {"OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "cannot read mesh: OFF the file ends after 1 of the 2 faces it "
                                                     "declares"},
      {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "cannot read mesh: OFF line 6: face 0 refers to vertex 3, but "
                                                     "the file has 3 vertices"},
      {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", "cannot read mesh: OFF line 6: face 0: the vertex index '-1' "
                                                      "is not a non-negative integer"},
      {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n", "cannot read mesh: OFF line 6: face 0 declares 4 corners but "
                                                     "lists 3"},
      {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n0\n", "cannot read mesh: OFF line 6: face 0 has no corners"},
      {"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3.5 0 1 2\n", "cannot read mesh: OFF line 6: face 0: the corner count "
                                                       "'3.5' is not a non-negative integer"},
      {std::string("OFF\n3 1\0 0\n", 11), "cannot read mesh: OFF the file holds a NUL byte; binary OFF is not supported (only the "
                         "ASCII format)"},
  };
  int n = 0;
  for (const Case& c : cases) {
    const std::string path = write_text("damaged" + std::to_string(n++) + ".off", c.text);
    CAPTURE(c.text);
    CHECK(error_of([&] { read_mesh(path); }) == path + ": " + c.message);
  }
}

TEST_CASE("load: OFF variants the format allows (no header, comments, ST, C, N, long polygons)") {
  MeshReport rep;
  // No header keyword, comments, a colour after each face.
  const std::string bare = write_text("bare.off", "# a triangle\n3 1 0\n0 0 0 # first\n1 0 0\n0 1 0\n\n3 0 1 2 255 0 0\n");
  CHECK(read_mesh(bare, &rep).num_faces() == 1);
  // Normals, colours of 4 numbers and texture coordinates on each vertex.
  const std::string stcn = write_text("stcn.off", "STCNOFF\n3 1 0\n0 0 0 0 0 1 1 0 0 1 0 0\n1 0 0 0 0 1 0 1 0 1 1 0\n"
                                                  "0 1 0 0 0 1 0 0 1 1 0 1\n3 0 1 2\n");
  const TriangleMesh t = read_mesh(stcn, &rep);
  CHECK(t.num_faces() == 1);
  CHECK(t.corner(0, 1) == Vec3d(1, 0, 0));
  // A convex 12-gon, which assimp's OFF reader alone would drop: fanned into
  // 10 triangles, one polygon of the file, the whole area kept.
  std::string gon = "OFF\n12 1 0\n";
  constexpr double kPi = 3.14159265358979323846;
  for (int k = 0; k < 12; ++k) gon += std::to_string(std::cos(2 * kPi * k / 12)) + " " + std::to_string(std::sin(2 * kPi * k / 12)) + " 0\n";
  gon += "12 0 1 2 3 4 5 6 7 8 9 10 11\n";
  const TriangleMesh g = read_mesh(write_text("gon.off", gon), &rep);
  CHECK(g.num_faces() == 10);
  CHECK(rep.input_faces == 1);
  CHECK(rep.polygons_split == 1);
  CHECK(g.total_area() == doctest::Approx(3.0).epsilon(1e-5));  // 12-gon of circumradius 1: 3 r^2 (6-digit coordinates)
}

TEST_CASE("bad mesh: damaged PLY headers are refused with the line") {
  const std::string vertex = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
  const std::string body = "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  struct Case {
    std::string text;
    const char* message;
  };
  const Case cases[] = {
      {"plyx\n", "PLY header line 1: not a PLY file (the first line is not 'ply')"},
      {"ply\nformat ascii 1.0\n" + vertex, "PLY header: the header has no end_header line"},
      {"ply\nformat ascii 2.0\n", "PLY header line 2: expected 'format ascii|binary_little_endian|binary_big_endian 1.0'"},
      {"ply\nformat ascii 1.0\nformat ascii 1.0\n", "PLY header line 3: a second format line"},
      {"ply\n" + vertex, "PLY header line 2: an element before the format line"},
      {"ply\nformat ascii 1.0\nproperty float x\n", "PLY header line 3: a property before any element"},
      {"ply\nformat ascii 1.0\nelement vertex -3\n", "PLY header line 3: expected 'element NAME COUNT' with COUNT an "
                                                     "integer below 2^32"},
      {"ply\nformat ascii 1.0\n" + vertex + "element face 1\nproperty list uchar int vertefloat z\nend_header\n" + body,
       "PLY header line 8: expected 'property TYPE NAME' or 'property list COUNT_TYPE TYPE NAME' with PLY types, got "
       "'property list uchar int vertefloat z'"},
      {"ply\nformat ascii 1.0\n" + vertex + "element face 1\nproperty list float int vertex_indices\nend_header\n" +
           body,
       "PLY header line 8: expected 'property TYPE NAME' or 'property list COUNT_TYPE TYPE NAME' with PLY types, got "
       "'property list float int vertex_indices'"},
      {"ply\nformat ascii 1.0\n" + vertex + "element face 1\nend_header\n" + body,
       "PLY header line 7: element 'face' has no properties"},
      {"ply\nformat ascii 1.0\nelemant vertex 3\n", "PLY header line 3: unknown keyword 'elemant'"},
      {"ply\nformat binary_little_endian 1.0\nelement vertex 1000\nproperty float x\nend_header\n" + body,
       "PLY header line 3: element 'vertex' declares 1000 entries of at least 4 bytes, more than the 26 bytes after "
       "the header can hold (with the elements before it)"},
  };
  int n = 0;
  for (const Case& c : cases) {
    const std::string path = write_text("damaged" + std::to_string(n++) + ".ply", c.text);
    CAPTURE(c.text);
    CHECK(error_of([&] { read_mesh(path); }) == path + ": cannot read mesh: " + c.message);
  }
}
